"""The skin fit's factorisation and re-solve beside libigl's, on the project's own problems
(issue 27), in one run: char1 (AnimatedDrawings) fitted by the tool to the Quaternius
mannequin (7.4k vertices) and to the project's mannequin at its own density (18k) and
subdivided (--subdivide 2 and 4: 72k and 290k; with --largest 8 as well: 1.16M), each fit's
first skin problem dumped (the pinned vertices, before any hold); then, in turns for each
round, `cargo bench --bench peer` on all of them and libigl (`libigl.py`, in a virtual
environment made here on the first run) on the same. Prints a Markdown table of the medians,
the re-solves' ratio, and the time our factor takes to be read twice from memory at the read
bandwidth the benchmark measured (a bound for the large problems; the small ones' factors
fit in the caches).

    python3 benches/peer/compare.py --largest   # PICCHAR_TESTDATA defaults to ../shared/testdata

Our crate is built at opt-level 3 in the dev profile, whose dependencies are already at that
level (debug assertions stay on, as in the README's other figures); the build is not timed.
Our factorisation's time includes assembling the energy and ordering it; libigl's precompute
is given the energy assembled. libigl's re-solve runs on one thread; ours builds its
right-hand side and reads its positions back on two above 64k vertices, and solves a
supernodal factor (290k and 1.16M here) on two as well.
"""

import argparse
import json
import os
import subprocess
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TOOL = "picture-character"
PEER_PACKAGES = ["libigl==2.6.3", "scipy==1.17.1", "numpy==2.4.6"]
# (problem name, template, subdivision) on char1.
PROBLEMS = [
    ("char1-quaternius", "gltf/cc0-humanoids/quaternius_ual2_mannequin_female.glb", 1),
    ("char1-mannequin", None, 1),
    ("char1-mannequin-x2", None, 2),
    ("char1-mannequin-x4", None, 4),
]
LARGEST = ("char1-mannequin-x8", None, 8)


def target_dir():
    metadata = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=ROOT, check=True, capture_output=True, text=True,
    ).stdout
    return Path(json.loads(metadata)["target_directory"])


def cargo(*arguments, env=None):
    """Runs cargo in the dev profile at opt-level 3; returns what it printed on stdout."""
    build_env = dict(os.environ, CARGO_PROFILE_DEV_OPT_LEVEL="3", **(env or {}))
    return subprocess.run(
        ["cargo", *arguments, "--profile", "dev"],
        cwd=ROOT, env=build_env, check=True, stdout=subprocess.PIPE, text=True,
    ).stdout


def peer_python(cache):
    """The virtual environment with libigl, made (or mended) on first use."""
    home = cache / "peer-venv"
    python = home / "bin" / "python"
    usable = python.exists() and subprocess.run([python, "-c", "import igl, scipy"]).returncode == 0
    if not usable:
        venv.create(home, with_pip=True)
        subprocess.run([python, "-m", "pip", "install", "-q", *PEER_PACKAGES], check=True)
    return python


def dump_problems(testdata, work, problems):
    # Built with the benchmark, so that both use the library as one build of it (a
    # benchmark's build turns on the development features).
    messages = cargo("build", "--bin", TOOL, "--bench", "peer", "--message-format=json")
    tools = [
        message["executable"]
        for message in map(json.loads, messages.splitlines())
        if message.get("target", {}).get("name") == TOOL and message.get("executable")
    ]
    if not tools:
        raise SystemExit(f"cargo built no {TOOL} executable")
    char1 = testdata / "characters" / "animated-drawings" / "char1"
    folders = []
    for name, template, parts in problems:
        template = testdata / template if template else ROOT / "assets/templates/mannequin.glb"
        folder = work / name
        subprocess.run(
            [
                tools[0], "fit",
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


def criterion_median(target, *names):
    estimates = target.joinpath("criterion", *names, "new", "estimates.json")
    return json.loads(estimates.read_text())["median"]["point_estimate"] * 1e-9


def duration(seconds):
    return f"{seconds * 1e3:.3g} ms" if seconds < 1 else f"{seconds:.3g} s"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--work", type=Path, help="where the problems go (default: target/peer)")
    parser.add_argument("--largest", action="store_true", help="add the 1.16M-vertex problem")
    arguments = parser.parse_args()
    target = target_dir()
    work = (arguments.work or target / "peer").resolve()
    testdata = Path(os.environ.get("PICCHAR_TESTDATA", ROOT.parent / "shared" / "testdata"))
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "bevy_picture_character"
    python = peer_python(cache)
    work.mkdir(parents=True, exist_ok=True)
    problems = PROBLEMS + [LARGEST] if arguments.largest else PROBLEMS
    folders = dump_problems(testdata.resolve(), work, problems)
    rows = []
    for turn in range(1, arguments.rounds + 1):
        cargo("bench", "--bench", "peer", env={"PICCHAR_PROBLEMS": os.pathsep.join(map(str, folders))})
        peer = subprocess.run(
            [python, Path(__file__).with_name("libigl.py"), *folders],
            check=True, stdout=subprocess.PIPE, text=True,
        )
        for line in peer.stdout.splitlines():
            theirs = json.loads(line)
            name = theirs["problem"]
            sizes = json.loads((work / name / "sizes-rust.json").read_text())
            bandwidth = sizes["read_bytes"] / criterion_median(target, sizes["read_bench"])
            ours = [criterion_median(target, f"peer, {name}", step) for step in ("factor", "re-solve")]
            rows.append((turn, theirs, *ours, 2 * sizes["factor_bytes"] / bandwidth, bandwidth))
    print(
        "| round | problem | vertices | pinned | factor: ours | libigl | re-solve: ours | libigl "
        "| re-solve, ours / libigl | factor read twice | re-solve / that | largest difference |"
    )
    print("| --- " * 12 + "|")
    for turn, theirs, factor, resolve, read_twice, bandwidth in rows:
        print(
            f"| {turn} | {theirs['problem']} | {theirs['vertices']} | {theirs['pinned']} "
            f"| {duration(factor)} | {duration(theirs['factor_s'])} "
            f"| {duration(resolve)} | {duration(theirs['resolve_s'])} "
            f"| {resolve / theirs['resolve_s']:.2f} "
            f"| {duration(read_twice)} at {bandwidth / 1e9:.1f} GB/s | {resolve / read_twice:.1f} "
            f"| {theirs.get('max_difference_px', float('nan')):.2g} px |"
        )


if __name__ == "__main__":
    main()
