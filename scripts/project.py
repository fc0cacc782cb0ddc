"""Where things are in this checkout, for every script and the Python tests (one place each):
the repository, cargo's target folder, the built `dlst` CLI and `DLST.fmu`, the ground-motion
folder and the named records, the FMI conformance tools, and the NAME=VALUE start values of the
scripts' `--set`.
"""
import json
import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# The records the CLI knows by name (`dlst run --record taft`): short name -> PEER file name.
# tests/python/test_project.py checks that the CLI resolves each name to this file.
RECORDS = {
    "taft": "RSN15_KERN_TAF021.AT2",
    "loma-prieta": "RSN753_LOMAP_CLS000-hor1.AT2",
    "el-centro": "RSN6_IMPVALL.I_I-ELC180.AT2",
    "kobe": "RSN1106_KOBE_KJM000.AT2",
}
TAFT = RECORDS["taft"]


def motions_dir(explicit=None) -> Path:
    """The ground-motion folder: `explicit`, else $DLST_MOTIONS, else the development checkout's
    folder beside the repository."""
    return Path(explicit or os.environ.get("DLST_MOTIONS") or REPO.parent / "shared" / "ground_motions")


def fmi_checkers_dir(explicit=None) -> Path:
    """The prebuilt FMI conformance tools (FMU Compliance Checker, Reference-FMUs' fmusim):
    `explicit`, else $DLST_FMI_CHECKERS, else the development checkout's folder beside the
    repository."""
    return Path(explicit or os.environ.get("DLST_FMI_CHECKERS") or REPO.parent / "shared" / "tools" / "fmi-checkers")


def cargo_target_dir() -> Path:
    """cargo's target folder for this workspace (honours CARGO_TARGET_DIR and .cargo/config)."""
    meta = subprocess.run(["cargo", "metadata", "--format-version", "1", "--no-deps"], cwd=REPO,
                          capture_output=True, text=True, check=True)
    return Path(json.loads(meta.stdout)["target_directory"])


def build_cli() -> Path:
    """Builds the `dlst` CLI (release) and returns the binary."""
    print("building the CLI: cargo build --release -p dlst-cli", flush=True)
    subprocess.run(["cargo", "build", "--release", "-p", "dlst-cli"], cwd=REPO, check=True)
    return cargo_target_dir() / "release" / "dlst"


def build_fmu(out=None) -> Path:
    """Packages DLST.fmu (`cargo run --release -p dlst-fmu`) to `out` (default target/fmu/DLST.fmu)."""
    out = Path(out) if out else cargo_target_dir() / "fmu" / "DLST.fmu"
    print(f"building {out}: cargo run --release -p dlst-fmu", flush=True)
    subprocess.run(["cargo", "run", "--release", "-q", "-p", "dlst-fmu", "--", "--out", str(out)], cwd=REPO, check=True)
    return out


def parse_value(text: str):
    """A NAME=VALUE value of `--set`: true/false as bool, numbers as int or float, anything else a string."""
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def start_values(items) -> dict:
    """`--set NAME=VALUE` arguments as FMU start values."""
    values = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set {item!r} is not NAME=VALUE")
        values[name.strip()] = parse_value(value.strip())
    return values


def replace_section(text: str, heading: str, section: str) -> str:
    """`text` (a Markdown page) with the section that starts with `heading` replaced in place by
    `section`, or, the first time, inserted before "## Reproduce" (docs/RESULTS.md: each generated
    section is written by its own script)."""
    start = text.find(heading)
    if start >= 0:
        end = text.find("\n## ", start + len(heading))
        rest = text[end + 1:] if end >= 0 else ""
        return text[:start] + section + ("\n" + rest if rest else "")
    at = text.find("## Reproduce")
    if at < 0:
        return text.rstrip("\n") + "\n\n" + section
    return text[:at] + section + "\n" + text[at:]
