"""The skin fit's factorisation and re-solve beside libigl's, on the project's own problems
(issue 27), in one run: char1 (AnimatedDrawings) fitted by the tool to the Quaternius
mannequin (7k vertices) and to the project's mannequin at its own density (18k) and
subdivided (--subdivide 2 and 4: 72k and 290k; with --largest 8 as well: 1.16M), each fit's
problem dumped; then, in turns for each round, `cargo bench --bench peer` on all of them and
libigl (`libigl.py`, in a virtual environment made here on the first run) on the same. Prints
a Markdown table of the medians, their ratios, and our re-solve's bound: the factor read
twice at the memory's read bandwidth as the benchmark timed it.

    PICCHAR_TESTDATA=../shared/testdata python3 benches/peer/compare.py

Our crate is built at opt-level 3 in the dev profile (its dependencies are already), as
release would build it; the build is not timed.
"""

import argparse
import json
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PEER_PACKAGES = ["libigl==2.6.3", "scipy==1.17.1", "numpy==2.4.6"]
# (problem name, template, subdivision) on char1.
PROBLEMS = [
    ("char1-quaternius", "gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb", 1),
    ("char1-mannequin", None, 1),
    ("char1-mannequin-x2", None, 2),
    ("char1-mannequin-x4", None, 4),
]
LARGEST = ("char1-mannequin-x8", None, 8)
BANDWIDTH_BENCH = ("read bandwidth, 512 MiB", 1 << 29)


def target_dir():
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


def cargo(*arguments, env=None, capture=False):
    build_env = dict(os.environ, CARGO_PROFILE_DEV_OPT_LEVEL="3", **(env or {}))
    return subprocess.run(
        ["cargo", *arguments, "--profile", "dev"],
        cwd=ROOT, env=build_env, check=True, capture_output=capture, text=True,
    ).stdout


def peer_python(cache):
    """The virtual environment with libigl, made on first use."""
    home = cache / "peer-venv"
    python = home / "bin" / "python"
    if not python.exists():
        venv.create(home, with_pip=True)
        subprocess.run([python, "-m", "pip", "install", "-q", *PEER_PACKAGES], check=True)
    return python


def dump_problems(testdata, work, problems):
    # Built with the benchmark, so that both use the library as one build of it (a
    # benchmark's build turns on the development features).
    messages = cargo(
        "build", "--bin", "picture-character", "--bench", "peer", "--message-format=json",
        capture=True,
    )
    tool = next(
        message["executable"]
        for message in map(json.loads, messages.splitlines())
        if message.get("target", {}).get("kind") == ["bin"] and message.get("executable")
    )
    char1 = testdata / "characters" / "animated-drawings" / "char1"
    folders = []
    for name, template, parts in problems:
        template = testdata / template if template else ROOT / "assets/templates/mannequin.glb"
        folder = work / name
        subprocess.run(
            [
                tool, "fit",
                "--picture", char1 / "texture.png",
                "--mask", char1 / "mask.png",
                "--joints", char1 / "char_cfg.yaml",
                "--template", template,
                "--subdivide", str(parts),
                "--out", work / f"{name}.glb",
                "--dump-problem", folder,
                "--force",
            ],
            check=True,
        )
        folders.append(folder)
    return folders


def criterion_median(*names):
    estimates = target_dir().joinpath("criterion", *names, "new", "estimates.json")
    return json.loads(estimates.read_text())["median"]["point_estimate"] * 1e-9


def milliseconds(seconds):
    return f"{seconds * 1e3:.3g} ms" if seconds < 1 else f"{seconds:.3g} s"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--work", type=Path, default=target_dir() / "peer")
    parser.add_argument("--largest", action="store_true", help="add the 1.16M-vertex problem")
    arguments = parser.parse_args()
    testdata = Path(os.environ.get("PICCHAR_TESTDATA", ROOT.parent / "shared" / "testdata"))
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "bevy_picture_character"
    python = peer_python(cache)
    arguments.work.mkdir(parents=True, exist_ok=True)
    problems = PROBLEMS + [LARGEST] if arguments.largest else PROBLEMS
    folders = dump_problems(testdata.resolve(), arguments.work.resolve(), problems)
    rows = []
    for round in range(1, arguments.rounds + 1):
        cargo("bench", "--bench", "peer", env={"PICCHAR_PROBLEMS": os.pathsep.join(map(str, folders))})
        peer = subprocess.run(
            [python, Path(__file__).with_name("libigl.py"), *folders],
            check=True, capture_output=True, text=True,
        )
        bench, size = BANDWIDTH_BENCH
        bandwidth = size / criterion_median(bench)
        for line in peer.stdout.splitlines():
            theirs = json.loads(line)
            name = theirs["problem"]
            factor_bytes = json.loads((arguments.work / name / "factor-rust.json").read_text())["factor_bytes"]
            ours = [criterion_median(f"peer, {name}", step) for step in ("factor", "re-solve")]
            rows.append((round, theirs, *ours, 2 * factor_bytes / bandwidth, bandwidth))
    print("| round | problem | vertices | pinned | factor: ours | libigl | re-solve: ours | libigl | ratio | bound | largest difference |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for round, theirs, factor, resolve, bound, bandwidth in rows:
        print(
            f"| {round} | {theirs['problem']} | {theirs['vertices']} | {theirs['pinned']} "
            f"| {milliseconds(factor)} | {milliseconds(theirs['factor_s'])} "
            f"| {milliseconds(resolve)} | {milliseconds(theirs['resolve_s'])} "
            f"| {resolve / theirs['resolve_s']:.2f} | {milliseconds(bound)} at {bandwidth / 1e9:.1f} GB/s "
            f"| {theirs.get('max_difference_px', float('nan')):.2g} px |"
        )


if __name__ == "__main__":
    sys.exit(main())
