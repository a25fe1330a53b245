#!/usr/bin/env python3
"""The JSON result of scripts/gpu_check.sh (docs/gpu_check.md, "The result").

    python3 scripts/gpu_check/write_result.py --records DIR --out FILE [--seconds N]

Reads the step records that gpu_check.sh wrote to DIR and the logs they name, prints one JSON object
on stdout and writes it to FILE. Exit status: 0 when every step passed, 1 when one failed, timed
out, was skipped for lack of time or is incomplete (a figure is missing).

The records (one file per step, NN-<name>.tsv, read in name order) are lines `key<TAB>value`; in a
value, backslash, tab and newline are written as \\\\, \\t and \\n. A key ending in [] is a list:
the line `key[]` alone starts it (empty), each `key[]<TAB>value` line adds one entry. Every record
has name and group (run | step | tests | bench); a step also has kind, status, exit_code, seconds,
limit_s and log. DIR/torch.json holds the wheel's facts (torch_query.py).
"""
import argparse
import datetime
import glob
import json
import os
import re
import socket
import sys
import traceback
import xml.etree.ElementTree as ET

# Statuses that are not a failure of the check.
PASSING = {"ok", "dry-run", "reused", "not-applicable"}
INT_KEYS = {"exit_code", "seconds", "limit_s", "rows", "jobs", "budget", "debs"}
BOOL_KEYS = {"dry_run", "ccache", "torch_sees_cuda"}
TAIL_LINES = 25


# ---- reading ------------------------------------------------------------------------------------
def unescape(s):
    return re.sub(r"\\(.)", lambda m: {"t": "\t", "n": "\n"}.get(m.group(1), m.group(1)), s)


def read_record(path):
    rec = {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f.read().split("\n"):
            if not line:
                continue
            key, tab, value = line.partition("\t")
            value = unescape(value)
            if key.endswith("[]"):
                items = rec.setdefault(key[:-2], [])
                if tab:
                    items.append(value)
                continue
            if key in INT_KEYS:
                try:
                    value = int(value)
                except ValueError:
                    pass
            elif key in BOOL_KEYS:
                value = {"true": True, "false": False, "1": True, "0": False}.get(value, None)
            rec[key] = value
    return rec


def read_text(path):
    if not path or not os.path.isfile(path):
        return ""
    with open(path, encoding="utf-8", errors="replace") as f:
        return f.read()


def log_tail(path, lines=TAIL_LINES):
    text = read_text(path)
    tail = "\n".join(text.splitlines()[-lines:])
    return "".join(c for c in tail if c == "\n" or c == "\t" or " " <= c <= "~")


# ---- parsers of the logs ------------------------------------------------------------------------
def parse_configure(text):
    out = {}
    m = re.search(r"^-- flexmap: libtorch (\S+)", text, re.M)
    if m:
        out["libtorch_found"] = m.group(1)
    m = re.search(r"^-- flexmap: C\+\+(\d+)", text, re.M)
    if m:
        out["cxx_standard"] = int(m.group(1))  # cmake/FlexmapTorchCompat.cmake's choice
    m = re.search(r"^-- flexmap: Catch2 (\S+)", text, re.M)
    if m:
        out["catch2"] = m.group(1)
    out["nvtoolsext_guard"] = "flexmap: CUDA::nvToolsExt is missing" in text
    return out


def parse_build(text):
    out = {}
    edges = re.findall(r"^\[(\d+)/(\d+)\]", text, re.M)
    if edges:
        out["edges_run"] = int(edges[-1][0])
        out["edges"] = int(edges[-1][1])
    elif "ninja: no work to do" in text:
        out["edges_run"] = out["edges"] = 0
    failed = re.findall(r"^FAILED: (.*)$", text, re.M)
    if failed:
        out["failed_edges"] = failed[:20]
    return out


def json_lines(text):
    """The JSON objects a benchmark printed, one per line starting with '{'."""
    results, bad = [], 0
    for line in text.splitlines():
        if line.startswith("{"):
            try:
                results.append(json.loads(line))
            except ValueError:
                bad += 1
    return results, bad


RULE = re.compile(r"^-{60,}$")
SUMMARY_COUNTS = re.compile(r"^test cases:\s*(\d+)\s*\|\s*(\d+) passed\s*\|\s*(\d+) failed", re.M)
SUMMARY_ALL = re.compile(r"^All tests passed \((\d+) assertions? in (\d+) test cases?\)", re.M)


def parse_catch_console(text):
    """Catch2's console report (the default reporter): (cases, passed, failed) from its summary, or
    None, and the names of the test cases with a failure. A failing case's block is a rule of '-', the
    case name (wrapped lines, sections indented), another rule, then its assertions; `FAILED:` in the
    block marks a failure (WARN messages print the same header without it)."""
    lines = text.splitlines()
    failing, i = [], 0
    while i < len(lines):
        if RULE.match(lines[i]):
            j = i + 1
            name_lines = []
            while j < len(lines) and not RULE.match(lines[j]):
                name_lines.append(lines[j])
                j += 1
            if j >= len(lines) or not name_lines:
                i = j
                continue
            name = []
            for line in name_lines:
                if name and line.startswith(" "):
                    break  # a section
                name.append(line.strip())
            k = j + 1
            failed = False
            while k < len(lines) and not RULE.match(lines[k]) and not lines[k].startswith("====="):
                if re.search(r":\d+: FAILED:\s*$", lines[k]):  # <file>:<line>: FAILED:
                    failed = True
                k += 1
            full = " ".join(name)
            if failed and full not in failing:
                failing.append(full)
            i = k
            continue
        i += 1
    summary = None
    m = SUMMARY_COUNTS.search(text)
    if m:
        summary = tuple(int(x) for x in m.groups())
    else:
        m = SUMMARY_ALL.search(text)
        if m:
            summary = (int(m.group(2)), int(m.group(2)), 0)
    return summary, failing


def norm(s):
    return " ".join(s.split())


def parse_junit(path):
    """ctest --output-junit: entry name -> {status, seconds, output}."""
    entries = {}
    root = ET.parse(path).getroot()
    for case in root.iter("testcase"):
        name = case.get("name", "?")
        status = "passed"
        if case.find("failure") is not None or case.get("status") == "fail":
            status = "failed"
        elif case.find("skipped") is not None or case.get("status") in ("notrun", "disabled"):
            status = "skipped"
        out = case.find("system-out")
        try:
            seconds = round(float(case.get("time", "0")), 2)
        except ValueError:
            seconds = None
        output = (out.text or "") if out is not None else ""
        entries[name] = {"status": status, "seconds": seconds, "output": output}
    return entries


CTEST_LINE = re.compile(r"^\s*\d+/\d+ Test\s+#\d+: (\S+) \.*\s*(.*?)\s+([\d.]+) sec\s*$", re.M)


def parse_ctest_log(text):
    """ctest's own lines (`1/2 Test #7: test_model_device ....   Passed    1.20 sec`) when there is no
    JUnit file; the output of a failing entry follows it (--output-on-failure)."""
    entries = {}
    matches = list(CTEST_LINE.finditer(text))
    for n, m in enumerate(matches):
        word = m.group(2).strip("* ").lower()
        if word.startswith("passed"):
            status = "passed"
        elif "skip" in word or "not run" in word:
            status = "skipped"
        elif "timeout" in word:
            status = "timeout"
        else:
            status = "failed"
        end = matches[n + 1].start() if n + 1 < len(matches) else len(text)
        entries[m.group(1)] = {"status": status, "seconds": float(m.group(3)), "output": text[m.end() : end]}
    return entries


def tests_section(rec, warnings):
    t = {k: rec[k] for k in ("status", "exit_code", "seconds", "limit_s", "log") if k in rec}
    t["selector"] = rec.get("selector", "")
    t["env"] = {"FLEXMAP_TEST_DEVICE": "cuda"}
    t["command"] = rec.get("command", [])
    if rec.get("junit"):
        t["junit"] = rec["junit"]
    status = rec.get("status")
    if status == "dry-run":
        return t
    # The JUnit file has each entry's whole output; ctest's log says which entry timed out. Without
    # the file (CMake < 3.21, or ctest killed) the log alone: the output of failing entries only.
    from_log = parse_ctest_log(read_text(rec.get("log")))
    entries = from_log
    if rec.get("junit"):
        try:
            entries = parse_junit(rec["junit"])
            for name, e in entries.items():
                if from_log.get(name, {}).get("status") == "timeout":
                    e["status"] = "timeout"
        except Exception as e:  # missing or truncated (ctest killed)
            warnings.append("tests: no readable %s (%s): results from the ctest log" % (rec["junit"], e))
            entries = from_log
    listed = {}
    for path in rec.get("case_lists", []):
        binary = os.path.basename(path).rsplit(".", 1)[0]
        names = [norm(x) for x in read_text(path).splitlines() if x.strip()]
        # Catch2 prints its errors (an unknown option) on the same stream: keep plausible lines only.
        if names and not any("nrecognised" in x or "rror" in x for x in names):
            listed[binary] = names
    cases, failing, passed, failed = {}, [], 0, 0
    out_entries = {}
    for binary in rec.get("binaries", []):
        entry = entries.get(binary + "_device")
        names = listed.get(binary)
        if entry is None:
            out_entries[binary + "_device"] = {"status": "not-run"}
            failing.append("%s: no ctest result (not built, or ctest stopped before it)" % binary)
            failed += len(names) if names else 1
            continue
        summary, bad = parse_catch_console(entry["output"])
        e = {"status": entry["status"], "seconds": entry["seconds"]}
        if summary:
            e["cases"], e["passed"], e["failed"] = summary
        out_entries[binary + "_device"] = e
        bad = [norm(x) for x in bad]
        per = {}
        if names:
            for name in names:
                if entry["status"] == "skipped":
                    per[name] = "skipped"
                elif name in bad:
                    per[name] = "failed"
                elif entry["status"] == "passed" or (summary and summary[2] == len(bad)):
                    per[name] = "passed"
                else:
                    per[name] = "no result"  # killed or crashed before its summary
            for name in bad:
                if name not in per:
                    per[name] = "failed"  # a wrapped name that did not match the list
        else:
            for name in bad:
                per[name] = "failed"
        cases[binary] = per
        if names:
            passed += sum(1 for s in per.values() if s == "passed")
            failed += sum(1 for s in per.values() if s in ("failed", "no result"))
        elif summary:
            passed += summary[1]
            failed += summary[2]
        elif entry["status"] in ("failed", "timeout"):
            failed += 1
        for name, s in per.items():
            if s in ("failed", "no result"):
                failing.append("%s: %s%s" % (binary, name, "" if s == "failed" else " (no result: crashed or killed)"))
        if entry["status"] in ("failed", "timeout") and not any(s in ("failed", "no result") for s in per.values()):
            failing.append("%s: the ctest entry failed outside a test case (see %s)" % (binary, rec.get("log")))
            failed += 1
    t["entries"] = out_entries
    t["cases"] = cases
    t["passed"], t["failed"], t["failing"] = passed, failed, failing
    if status == "ok":
        if failed:
            status = "failed"
        elif not out_entries or all(e["status"] == "skipped" for e in out_entries.values()):
            status = "no-tests"
    t["status"] = status
    if status not in PASSING:
        t["log_tail"] = log_tail(rec.get("log"))
    return t


def bench_section(rec):
    b = step_fields(rec)
    for key in ("command", "keep", "rows", "when", "reason"):
        if key in rec:
            b[key] = rec[key]
    if rec.get("status") != "ok":
        return b
    results, bad_lines = json_lines(read_text(rec.get("log")))
    keep = rec.get("keep", [])
    figures, missing = [], []
    for n, r in enumerate(results):
        figures.append({k: r[k] for k in keep if k in r})
        for k in keep:
            v = r.get(k)
            if v is None or (isinstance(v, (int, float)) and not isinstance(v, bool) and v < 0):
                missing.append("%s (line %d)" % (k, n + 1))
    b["figures"] = figures
    status = "ok"
    if len(results) < rec.get("rows", 0):
        status = "incomplete"
        b["error"] = "printed %d JSON line(s), %d expected" % (len(results), rec.get("rows", 0))
    if bad_lines:
        b["unreadable_lines"] = bad_lines
    if missing:
        status = "incomplete"
        b["missing"] = missing
        if any(m.startswith(("peak_mib", "cuda_peak_gib")) for m in missing):
            b["note"] = "a CUDA peak of -1: the build found no libc10_cuda (FLEXMAP_WITH_CUDA unset)"
    b["status"] = status
    if status not in PASSING:
        b["log_tail"] = log_tail(rec.get("log"))
    return b


def step_fields(rec):
    s = {}
    for key in ("status", "exit_code", "seconds", "limit_s", "log", "error"):
        if key in rec:
            s[key] = rec[key]
    if s.get("status") not in PASSING and rec.get("log"):
        s["log_tail"] = log_tail(rec["log"])
    return s


def step_section(rec):
    s = step_fields(rec)
    skip = {"name", "group", "kind", "status", "exit_code", "seconds", "limit_s", "log", "error"}
    for key, value in rec.items():
        if key not in skip:
            s[key] = value
    text = read_text(rec.get("log")) if rec.get("status") not in ("dry-run", "skipped") else ""
    if rec.get("kind") == "configure" and text:
        s.update(parse_configure(text))
    elif rec.get("kind") == "build" and text:
        s.update(parse_build(text))
    return s


# ---- the result ---------------------------------------------------------------------------------
def major_minor(v):
    m = re.match(r"(\d+)\.(\d+)", v or "")
    return m.groups() if m else None


def build_result(records_dir, seconds):
    records = [read_record(p) for p in sorted(glob.glob(os.path.join(records_dir, "[0-9]*-*.tsv")))]
    torch = {}
    if os.path.isfile(os.path.join(records_dir, "torch.json")):
        with open(os.path.join(records_dir, "torch.json")) as f:
            torch = json.load(f)
    run = next((r for r in records if r.get("group") == "run"), {})
    warnings = list(run.get("warnings", []))
    steps, benches, tests = {}, {}, None
    for rec in records:
        group, name = rec.get("group"), rec.get("name", "?")
        try:
            if group == "step":
                steps[name] = step_section(rec)
            elif group == "tests":
                tests = tests_section(rec, warnings)
            elif group == "bench":
                benches[name] = bench_section(rec)
        except Exception as e:  # a parser's bug must not lose the result
            warnings.append("%s: its record could not be read (%s: %s)" % (name, type(e).__name__, e))
            (benches if group == "bench" else steps)[name] = step_fields(rec)
    cuda, toolkit = torch.get("cuda"), run.get("cuda_toolkit")
    if cuda and cuda != "None" and toolkit and major_minor(cuda) != major_minor(toolkit):
        warnings.append(
            "torch was built for CUDA %s, the toolkit is %s: the executables load the toolkit's libcudart "
            "(use the same major.minor if anything fails at run time)" % (cuda, toolkit)
        )
    failed = [n for n, s in steps.items() if s.get("status") not in PASSING]
    if tests is not None and tests.get("status") not in PASSING:
        failed.append("tests")
    failed += [n for n, b in benches.items() if b.get("status") not in PASSING]
    build_seconds = sum(r.get("seconds", 0) for r in records if r.get("kind") == "build" and r.get("group") == "step")
    cuda_ok = torch.get("cuda_ok")
    result = {
        "check": "scripts/gpu_check.sh",
        "ok": not failed,
        "dry_run": bool(run.get("dry_run")),
        "phases": run.get("phases", []),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "host": socket.gethostname(),
        "torch": {
            "version": torch.get("version", ""),
            "cuda": cuda or "",
            "cxx11_abi": torch.get("abi", run.get("torch_abi", "")),
            "cmake_prefix": run.get("torch_prefix", torch.get("cmake", "")),
            "cudnn": torch.get("cudnn_library", ""),
            "nccl": torch.get("nccl", ""),
        },
        "cuda_toolkit": {"nvcc": run.get("nvcc", ""), "version": toolkit or ""},
        "gpu": {
            "name": torch.get("gpu", run.get("gpu", "")),
            "capability": torch.get("arch", ""),
            "driver": run.get("driver", ""),
            "torch_sees_cuda": {"1": True, "0": False}.get(cuda_ok),
        },
        "glibc": run.get("glibc", ""),
        "tools": {k: run.get(k, "") for k in ("cxx", "cmake", "ninja", "ccache")},
        "jobs": run.get("jobs"),
        "budget_s": run.get("budget"),
        "build_seconds": build_seconds,
        "total_seconds": seconds,
        "steps": steps,
    }
    if tests is not None:
        result["tests"] = tests
    if benches:
        result["benchmarks"] = benches
    result["failed"] = failed
    result["warnings"] = warnings
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", required=True, help="the folder of step records")
    parser.add_argument("--out", required=True, help="the JSON file to write")
    parser.add_argument("--seconds", type=int, default=None, help="the check's run time so far")
    args = parser.parse_args()
    try:
        result = build_result(args.records, args.seconds)
    except Exception as e:  # still one JSON object, saying what went wrong
        result = {
            "check": "scripts/gpu_check.sh",
            "ok": False,
            "failed": ["result"],
            "error": "write_result.py: %s: %s" % (type(e).__name__, e),
            "traceback": traceback.format_exc(),
        }
    text = json.dumps(result, indent=1)
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text + "\n")
    os.replace(tmp, args.out)
    print(text)
    if result.get("failed"):
        print("gpu_check: failed or incomplete: %s" % ", ".join(result["failed"]), file=sys.stderr)
    return 0 if result.get("ok") else 1


if __name__ == "__main__":
    sys.exit(main())
