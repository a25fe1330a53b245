#!/usr/bin/env python3
"""Stand-in libraries for the gpu_check prefix (docs/gpu_check.md, "The packages").

    python3 scripts/gpu_check/make_stubs.py STUBS_TXT OUT_DIR

For every soname in STUBS_TXT (scripts/fetch_gpu_debs.sh's stubs.txt: "<soname> [<symbol> [noop]]"
lines) writes OUT_DIR/<soname>.c, a small C file that defines the listed functions: each prints
which function of which library was called and aborts, but those marked "noop" (called by
imgcodecs' codec registration) simply return. Prints the sonames, one per line; prefix.sh compiles
each file into <soname>. libopencv_imgcodecs needs these libraries to load (it is linked with
BIND_NOW); FlexMap never calls them (GDAL, DICOM and OpenEXR images), and the real ones would bring
about 55 MiB of .debs.
"""
import os
import sys


def read_stubs(path):
    """soname -> [(symbol, noop)] in file order; a soname alone gets an empty list."""
    stubs = {}
    with open(path) as f:
        for line in f:
            words = line.split("#", 1)[0].split()
            if not words:
                continue
            symbols = stubs.setdefault(words[0], [])
            if len(words) >= 2:
                symbols.append((words[1], len(words) >= 3 and words[2] == "noop"))
    return stubs


def c_source(soname, symbols, source):
    lines = [
        "/* Written by scripts/gpu_check/make_stubs.py from %s: a stand-in for %s. */" % (source, soname),
        "#include <stdio.h>",
        "#include <stdlib.h>",
        "static void called(const char* f) {",
        '  fprintf(stderr, "gpu_check stub: %%s of %s was called; this prefix has no %s\\n", f);' % (soname, soname),
        "  abort();",
        "}",
    ]
    for i, (symbol, noop) in enumerate(symbols):
        lines.append('void f%d(void) __asm__("%s");' % (i, symbol))
        lines.append("void f%d(void) {}" % i if noop else 'void f%d(void) { called("%s"); }' % (i, symbol))
    return "\n".join(lines) + "\n"


def main(argv):
    if len(argv) != 3:
        print("usage: make_stubs.py STUBS_TXT OUT_DIR", file=sys.stderr)
        return 2
    stubs = read_stubs(argv[1])
    if not stubs:
        print("make_stubs: %s lists no library" % argv[1], file=sys.stderr)
        return 1
    os.makedirs(argv[2], exist_ok=True)
    for soname, symbols in stubs.items():
        with open(os.path.join(argv[2], soname + ".c"), "w") as f:
            f.write(c_source(soname, symbols, argv[1]))
        print(soname)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
