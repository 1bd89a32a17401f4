"""bench/gpu.sh's helper: find the NVIDIA OpenCL driver, list the OpenCL platforms, write the
record.

    python3 bench/gpu_icd.py discover --work DIR --json FILE [--search DIR ...] [--no-ldconfig]
                                      [--vendors DIR]
    python  bench/gpu_icd.py platforms --json FILE        (needs pyopencl and clrough)
    python3 bench/gpu_icd.py record --work DIR --out FILE
    python  bench/gpu_icd.py compare-methods --L L --work DIR   (needs clrough)

``discover`` uses the standard library only (it runs before anything is installed): it looks
for ``libnvidia-opencl.so.1`` (else ``libnvidia-opencl.so.<version>``) in the search folders
(default: the usual driver folders, ``$LD_LIBRARY_PATH`` and ``ldconfig -p``), reads the ICD
files of the vendors folder (``$OCL_ICD_VENDORS`` if it is a folder, else
``/etc/OpenCL/vendors``) and, if none of them names the library where the loader will find it,
writes ``DIR/icd/`` (a copy of those ICD files plus ``clrough-nvidia.icd`` naming the
library's absolute path) for ``OCL_ICD_VENDORS``; if the library's folder is not in the dynamic
loader's search (the driver's other libraries are found there), it says to add it to
``LD_LIBRARY_PATH``. It prints what it found and saves it as JSON.

``platforms`` prints a ``clinfo``-like list through pyopencl, and the device that clrough picks
(``$CLROUGH_DEVICE``); it exits 1 if that device is not there.

``record`` assembles ``gpu-check.json`` from the discovery, the platform list and the step log
(``DIR/steps.tsv``) that bench/gpu.sh writes.

``compare-methods`` simulates one draw with ``--scan pruned`` and with ``--scan brute`` and
checks d0 and the contacts equal bit for bit (``DIR/methods-L<L>.json``).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import platform
import shutil
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

LIBRARY = "libnvidia-opencl.so.1"
DEFAULT_SEARCH = [
    "/usr/local/nvidia/lib64",
    "/usr/local/nvidia/lib",
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/x86_64-linux-gnu/nvidia/current",
    "/lib/x86_64-linux-gnu",
    "/usr/lib64",
    "/lib64",
    "/usr/lib",
    "/usr/local/cuda/compat",
    "/usr/local/cuda/lib64",
    "/usr/lib/wsl/lib",
]
DEFAULT_VENDORS = "/etc/OpenCL/vendors"
ALPHA, B = 4.0, 0.46  # compare-methods: bench/scan.py's and bench/large.py's family


def ldconfig_paths(name_prefix: str) -> list[str]:
    """Paths that ``ldconfig -p`` lists for libraries whose name starts with ``name_prefix``."""
    exe = shutil.which("ldconfig") or (
        "/sbin/ldconfig" if os.path.exists("/sbin/ldconfig") else None
    )
    if exe is None:
        return []
    try:
        out = subprocess.run([exe, "-p"], capture_output=True, text=True, timeout=20).stdout
    except (OSError, subprocess.SubprocessError):
        return []
    paths = []
    for line in out.splitlines():
        line = line.strip()
        if line.startswith(name_prefix) and "=>" in line:
            paths.append(line.split("=>", 1)[1].strip())
    return paths


def find_libraries(search: list[str], use_ldconfig: bool) -> tuple[list[dict], list[str]]:
    """Every ``libnvidia-opencl.so*`` in ``search`` (and ldconfig's cache): dicts with path,
    realpath, bytes and where it was found; the ``.so.1`` names first."""
    found, seen = [], set()

    def add(path: str, where: str) -> None:
        if not os.path.isfile(path):
            return
        key = os.path.abspath(path)
        if key in seen:
            return
        seen.add(key)
        found.append(
            {
                "path": key,
                "realpath": os.path.realpath(path),
                "bytes": os.path.getsize(path),
                "found_by": where,
            }
        )

    for folder in search:
        for path in sorted(glob.glob(os.path.join(folder, "libnvidia-opencl.so*"))):
            add(path, f"search folder {folder}")
    ldconfig = ldconfig_paths("libnvidia-opencl.so") if use_ldconfig else []
    for path in ldconfig:
        add(path, "ldconfig -p")
    found.sort(key=lambda f: (os.path.basename(f["path"]) != LIBRARY, f["path"]))
    return found, ldconfig


def read_icds(vendors: str) -> list[dict]:
    """The ICD files of a vendors folder: path and the library each names."""
    icds = []
    for path in sorted(glob.glob(os.path.join(vendors, "*.icd"))):
        try:
            names = Path(path).read_text(errors="replace").strip()
        except OSError as exc:
            names = f"<unreadable: {exc}>"
        icds.append({"path": path, "library": names})
    return icds


def icd_reaches(icd: dict, libraries: list[dict], ldconfig: list[str], ld_path: list[str]) -> bool:
    """Whether an ICD file names one of the found NVIDIA libraries in a way the loader resolves:
    an absolute path to it, or a bare name that ldconfig's cache or $LD_LIBRARY_PATH holds."""
    name = icd["library"]
    if "libnvidia-opencl" not in name:
        return False
    if os.path.isabs(name):
        return os.path.isfile(name)
    dirs = {os.path.dirname(p) for p in ldconfig} | set(ld_path)
    return any(
        os.path.basename(lib["path"]) == name
        and (os.path.dirname(lib["path"]) in dirs or lib["found_by"] == "ldconfig -p")
        for lib in libraries
    )


def nvidia_smi() -> dict:
    """What nvidia-smi says of the GPUs, if it is here."""
    exe = shutil.which("nvidia-smi")
    if exe is None:
        return {"present": False}
    try:
        proc = subprocess.run(
            [exe, "--query-gpu=name,driver_version,memory.total", "--format=csv,noheader"],
            capture_output=True,
            text=True,
            timeout=20,
        )
    except (OSError, subprocess.SubprocessError) as exc:
        return {"present": True, "error": str(exc)}
    return {
        "present": True,
        "path": exe,
        "rc": proc.returncode,
        "gpus": [line.strip() for line in proc.stdout.splitlines() if line.strip()],
        "stderr": proc.stderr.strip()[-500:],
    }


def discover(args) -> int:
    env_vendors = os.environ.get("OCL_ICD_VENDORS", "")
    vendors = args.vendors or (env_vendors if os.path.isdir(env_vendors) else DEFAULT_VENDORS)
    ld_path = [p for p in os.environ.get("LD_LIBRARY_PATH", "").split(":") if p]
    search = args.search if args.search else DEFAULT_SEARCH + ld_path
    libraries, ldconfig = find_libraries(search, not args.no_ldconfig)
    icds = read_icds(vendors)
    for icd in icds:
        icd["names_nvidia_reachably"] = icd_reaches(icd, libraries, ldconfig, ld_path)
    record = {
        "library_name": LIBRARY,
        "search_folders": search,
        "ldconfig_used": not args.no_ldconfig,
        "libraries_found": libraries,
        "vendors_folder": vendors,
        "vendors_folder_exists": os.path.isdir(vendors),
        "icd_files": icds,
        "OCL_ICD_VENDORS_before": env_vendors or None,
        "icd_written": None,
        "OCL_ICD_VENDORS": env_vendors or None,
        "nvidia_smi": nvidia_smi(),
    }
    print(f"searched for {LIBRARY} (else libnvidia-opencl.so.<version>) in:")
    for folder in search:
        print(f"  {folder}{'' if os.path.isdir(folder) else '  (no such folder)'}")
    print(
        "  ldconfig -p: "
        + ("not used" if args.no_ldconfig else (", ".join(ldconfig) or "lists no libnvidia-opencl"))
    )
    if libraries:
        for lib in libraries:
            real = f" -> {lib['realpath']}" if lib["realpath"] != lib["path"] else ""
            print(f"FOUND {lib['path']}{real} ({lib['bytes']} bytes; {lib['found_by']})")
    else:
        print("NOT FOUND: no libnvidia-opencl.so* anywhere above: no NVIDIA OpenCL driver here")
    print(f"ICD files in {vendors}" + ("" if os.path.isdir(vendors) else " (no such folder)") + ":")
    for icd in icds:
        mark = "names the NVIDIA driver" if icd["names_nvidia_reachably"] else "other"
        print(f"  {icd['path']}: {icd['library']}  [{mark}]")
    if not icds:
        print("  none")
    smi = record["nvidia_smi"]
    print(
        "nvidia-smi: "
        + (
            "not here"
            if not smi["present"]
            else "; ".join(
                smi.get("gpus") or [smi.get("error") or smi.get("stderr") or "no GPUs listed"]
            )
        )
    )
    if libraries and not any(icd["names_nvidia_reachably"] for icd in icds):
        folder = Path(args.work) / "icd"
        folder.mkdir(parents=True, exist_ok=True)
        for icd in icds:  # keep every other vendor the loader would have seen
            shutil.copy(icd["path"], folder / os.path.basename(icd["path"]))
        target = folder / "clrough-nvidia.icd"
        target.write_text(libraries[0]["path"] + "\n")
        record["icd_written"] = {
            "path": str(target),
            "library": libraries[0]["path"],
            "copied": [icd["path"] for icd in icds],
        }
        record["OCL_ICD_VENDORS"] = str(folder)
        print(
            f"WROTE {target} naming {libraries[0]['path']}"
            + (f" (with copies of the {len(icds)} ICD file(s) of {vendors})" if icds else "")
        )
        print(f"OCL_ICD_VENDORS={folder}")
    elif libraries:
        print("an ICD file already names the NVIDIA driver: none written")
    # The driver's own needs (libcuda.so.1 and others beside it) are found by the dynamic
    # loader's search, not by the ICD file's path: its folder must be in that search.
    record["LD_LIBRARY_PATH_add"] = None
    if libraries:
        folder = os.path.dirname(libraries[0]["path"])
        if folder not in {os.path.dirname(p) for p in ldconfig} | set(ld_path) | {
            "/lib",
            "/usr/lib",
            "/lib64",
            "/usr/lib64",
        }:
            record["LD_LIBRARY_PATH_add"] = folder
            print(
                f"{folder} is not in ldconfig's cache nor in $LD_LIBRARY_PATH: "
                f"LD_LIBRARY_PATH={folder}:$LD_LIBRARY_PATH (for the driver's own libraries)"
            )
    record["gpu_driver_found"] = bool(libraries)
    Path(args.json).write_text(json.dumps(record, indent=2) + "\n")
    return 0 if libraries else 1


def platforms(args) -> int:
    """clinfo-like list through pyopencl, and clrough's choice of device."""
    record: dict = {
        "platforms": [],
        "selected": None,
        "error": None,
        "CLROUGH_DEVICE": os.environ.get("CLROUGH_DEVICE"),
        "OCL_ICD_VENDORS": os.environ.get("OCL_ICD_VENDORS"),
    }
    try:
        from importlib.metadata import version
        import pyopencl as cl

        record["pyopencl"] = version("pyopencl")
        for p in cl.get_platforms():
            entry = {
                "name": p.name.strip(),
                "vendor": p.vendor.strip(),
                "version": p.version.strip(),
                "devices": [],
            }
            print(f"platform: {entry['name']} ({entry['vendor']}; {entry['version']})")
            for d in p.get_devices():
                dev = {
                    "name": d.name.strip(),
                    "type": cl.device_type.to_string(d.type),
                    "version": d.version.strip(),
                    "driver": d.driver_version.strip(),
                    "compute_units": d.max_compute_units,
                    "max_clock_mhz": d.max_clock_frequency,
                    "global_mem_bytes": d.global_mem_size,
                    "max_alloc_bytes": d.max_mem_alloc_size,
                    "local_mem_bytes": d.local_mem_size,
                    "max_work_group_size": d.max_work_group_size,
                    "fp64": "cl_khr_fp64" in d.extensions,
                }
                entry["devices"].append(dev)
                print(
                    f"  device: {dev['name']} [{dev['type']}] {dev['version']}, driver "
                    f"{dev['driver']}, {dev['compute_units']} compute units at "
                    f"{dev['max_clock_mhz']} MHz, {dev['global_mem_bytes'] / 2**30:.1f} GiB "
                    f"global (max alloc {dev['max_alloc_bytes'] / 2**30:.1f} GiB), "
                    f"{dev['local_mem_bytes'] // 1024} KiB local, work group <= "
                    f"{dev['max_work_group_size']}"
                )
            record["platforms"].append(entry)
    except Exception as exc:  # recorded, not hidden: the caller fails on it
        record["error"] = f"{type(exc).__name__}: {exc}"
        print(f"pyopencl lists no platforms: {record['error']}")
    if record["error"] is None:
        try:
            from clrough.device import describe, find_device

            device = find_device()
            record["selected"] = describe(device)
            print(
                f"clrough's device (CLROUGH_DEVICE={record['CLROUGH_DEVICE']!r}): "
                f"{record['selected']['platform']}: {record['selected']['name']}"
            )
        except Exception as exc:
            record["error"] = f"{type(exc).__name__}: {exc}"
            print(f"NO DEVICE for CLROUGH_DEVICE={record['CLROUGH_DEVICE']!r}: {record['error']}")
    try:
        from clrough.fft import available_backends

        record["fft_backends"] = available_backends()
        print(f"FFT backends importable: {', '.join(record['fft_backends'])}")
    except Exception as exc:
        record["fft_backends_error"] = f"{type(exc).__name__}: {exc}"
    Path(args.json).write_text(json.dumps(record, indent=2) + "\n")
    return 0 if record["selected"] else 1


def read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def record(args) -> int:
    """gpu-check.json from the pieces bench/gpu.sh left in the work folder."""
    work = Path(args.work)
    steps = []
    steps_file = work / "steps.tsv"
    lines = steps_file.read_text().splitlines() if steps_file.exists() else []
    for line in lines:
        name, status, rc, seconds, limit, command, log = line.split("\t")
        tail = []
        if log and Path(log).exists():
            tail = Path(log).read_text(errors="replace").splitlines()[-args.tail :]
        steps.append(
            {
                "name": name,
                "status": status,
                "rc": None if rc == "" else int(rc),
                "seconds": float(seconds),
                "limit_s": None if limit == "" else int(limit),
                "command": command,
                "log_tail": tail,
            }
        )
    options = read_json(work / "options.json") or {}
    listing = read_json(work / "platforms.json")
    problems = [
        f"step {s['name']}: {s['status']}"
        for s in steps
        if s["status"] not in ("passed", "skipped (not asked for)")
    ]
    if args.stopped is not None:
        problems.insert(
            0,
            f"bench/gpu.sh stopped early (exit {args.stopped}): the steps after "
            "the last one listed did not run",
        )
    wanted = options.get("device")
    if listing is None or not listing.get("selected"):
        problems.insert(
            0,
            f"the device asked for ({wanted!r}) was NOT found"
            + (f": {listing['error']}" if listing and listing.get("error") else ""),
        )
    out = {
        "check": "clrough GPU check (bench/gpu.sh)",
        "date": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "host": {"node": platform.node(), "system": platform.platform(), "cores": os.cpu_count()},
        "options": options,
        "discovery": read_json(work / "discovery.json"),
        "opencl": listing,
        "steps": steps,
        "scan_methods": [read_json(p) for p in sorted(work.glob("methods-L*.json"))],
        "results_copied": (work / "copied.txt").read_text().split()
        if (work / "copied.txt").exists()
        else [],
        "ok": not problems,
        "problems": problems,
    }
    Path(args.out).write_text(json.dumps(out, indent=2) + "\n")
    print(f"saved {args.out}")
    return 0 if not problems else 1


def compare_methods(args) -> int:
    """One draw simulated twice, ``--scan pruned`` and ``--scan brute`` (``clrough simulate`` on
    the device of $CLROUGH_DEVICE): d0 and contacts compared bit for bit, the times of each."""
    import numpy as np

    work = Path(args.work)
    L = f"{args.L:g}"
    record = {
        "alpha": ALPHA,
        "b": B,
        "L_tilde": args.L,
        "draws": args.draws,
        "seed": 0,
        "methods": {},
    }
    runs = {}
    for method in ("pruned", "brute"):
        out = work / f"methods-L{L}-{method}"
        shutil.rmtree(out, ignore_errors=True)
        cmd = [
            sys.executable,
            "-m",
            "clrough.cli",
            "simulate",
            "--alpha",
            str(ALPHA),
            "--b",
            str(B),
            "--L",
            L,
            "--draws",
            str(args.draws),
            "--seed",
            "0",
            "--out",
            str(out),
            "--quiet",
            "--scan",
            method,
        ]
        print("$ " + " ".join(cmd), flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if proc.returncode:
            print(proc.stdout + proc.stderr)
            record["methods"][method] = {"rc": proc.returncode, "stderr": proc.stderr[-2000:]}
            record["identical"] = False
            Path(work / f"methods-L{L}.json").write_text(json.dumps(record, indent=2) + "\n")
            return 1
        summary = json.loads((out / "summary.json").read_text())
        runs[method] = out
        record["methods"][method] = {
            "wall_s": wall,
            **summary["timings"],
            "scan_method": summary["scan_method"],
            "scan_pairs_fraction": summary.get("scan_pairs_fraction"),
            "fft_backend": summary["fft_backend"],
            "device": summary["device"]["name"],
            "positions": summary["grid"]["positions"],
            "Ls": summary["grid"]["slider_shape"][0],
        }
        m = record["methods"][method]
        print(
            f"  {method}: scan {m['scan_s']:.3f} s, generation {m['generate_s']:.3f} s, "
            f"process {wall:.1f} s; device {m['device']}, fft {m['fft_backend']}",
            flush=True,
        )
    same = {}
    for name in ("d0", "contacts"):
        a, b = (np.load(runs[m] / f"{name}.npy") for m in ("pruned", "brute"))
        same[name] = bool(
            a.shape == b.shape
            and np.array_equal(
                a.view(np.uint32) if a.dtype == np.float32 else a,
                b.view(np.uint32) if b.dtype == np.float32 else b,
            )
        )
    record["identical"] = all(same.values())
    record["identical_arrays"] = same
    p, bf = record["methods"]["pruned"]["scan_s"], record["methods"]["brute"]["scan_s"]
    record["brute_over_pruned_scan_s"] = bf / p if p > 0 else None
    print(
        f"L~={L}: pruned and brute force {'IDENTICAL' if record['identical'] else 'DIFFER'} "
        f"(d0 bits {same['d0']}, contacts {same['contacts']}); scan time brute / pruned "
        f"{bf:.3f} / {p:.3f} s"
    )
    Path(work / f"methods-L{L}.json").write_text(json.dumps(record, indent=2) + "\n")
    return 0 if record["identical"] else 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("discover")
    d.add_argument("--work", required=True, help="folder for the ICD files written")
    d.add_argument("--json", required=True)
    d.add_argument("--search", nargs="*", help="folders to search instead of the usual ones")
    d.add_argument("--no-ldconfig", action="store_true")
    d.add_argument(
        "--vendors",
        help="ICD vendors folder to read (default: $OCL_ICD_VENDORS "
        f"if a folder, else {DEFAULT_VENDORS})",
    )
    pl = sub.add_parser("platforms")
    pl.add_argument("--json", required=True)
    r = sub.add_parser("record")
    r.add_argument("--work", required=True)
    r.add_argument("--out", required=True)
    r.add_argument("--tail", type=int, default=30, help="log lines kept per step")
    r.add_argument("--stopped", type=int, help="bench/gpu.sh stopped early with this status")
    c = sub.add_parser("compare-methods")
    c.add_argument("--L", type=float, required=True)
    c.add_argument("--draws", type=int, default=1)
    c.add_argument("--work", required=True)
    args = p.parse_args()
    return {
        "discover": discover,
        "platforms": platforms,
        "record": record,
        "compare-methods": compare_methods,
    }[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
