#!/usr/bin/env python3
"""The PyTorch wheel's facts for scripts/gpu_check.sh (docs/gpu_check.md).

    python3 scripts/gpu_check/torch_query.py [--json FILE]

Prints `key=value` lines that gpu_check.sh reads (version, cuda, abi, cmake, cuda_ok, gpu, arch,
cudnn_include, cudnn_library, nccl) and, with --json, writes the same facts as a JSON object for
write_result.py. Keys whose value is unknown are left out. Exits 1 when torch cannot be imported.
"""
import argparse
import glob
import json
import os
import sys


def nvidia_dirs():
    """The folders of the wheel's `nvidia` namespace package (the nvidia-*-cu* pip packages)."""
    try:
        import nvidia  # noqa: F401  (a namespace package: several folders)
    except Exception:
        return []
    return [p for p in getattr(nvidia, "__path__", []) if os.path.isdir(p)]


def first(patterns):
    for pattern in patterns:
        hits = sorted(glob.glob(pattern))
        if hits:
            return hits[0]
    return None


def package_file(root, package, header):
    """<root>/<package>/include/<header>, or <root>/<any>/include/<header>; None if neither exists."""
    return first([os.path.join(root, package, "include", header), os.path.join(root, "*", "include", header)])


def query():
    import torch

    facts = {
        "version": torch.__version__,
        "cuda": str(torch.version.cuda),
        "abi": str(int(torch._C._GLIBCXX_USE_CXX11_ABI)),
        "cmake": torch.utils.cmake_prefix_path,
    }
    ok = torch.cuda.is_available()
    facts["cuda_ok"] = str(int(ok))
    if ok:
        facts["gpu"] = torch.cuda.get_device_name(0)
        facts["arch"] = "%d.%d" % torch.cuda.get_device_capability(0)
    # cuDNN and NCCL of the wheel's nvidia-* packages (nvidia/cudnn, nvidia/nccl, or nvidia/cu13/...
    # in the CUDA 13 layout), for libtorch's CMake config and the NCCL build.
    for root in nvidia_dirs():
        header = package_file(root, "cudnn", "cudnn.h")
        if header and "cudnn_include" not in facts:
            lib = first([os.path.join(os.path.dirname(os.path.dirname(header)), "lib", "libcudnn.so*")])
            if lib:
                facts["cudnn_include"] = os.path.dirname(header)
                facts["cudnn_library"] = lib
        header = package_file(root, "nccl", "nccl.h")
        if header and "nccl" not in facts:
            facts["nccl"] = os.path.dirname(os.path.dirname(header))  # NCCL_HOME: include/nccl.h below it
    return facts


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="also write the facts to this JSON file")
    args = parser.parse_args()
    try:
        facts = query()
    except Exception as e:  # no torch, a broken wheel: gpu_check.sh reports the log
        print("torch_query: %s: %s" % (type(e).__name__, e), file=sys.stderr)
        return 1
    for key, value in facts.items():
        print("%s=%s" % (key, str(value).replace("\n", " ")))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(facts, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
