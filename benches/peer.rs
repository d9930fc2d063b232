//! The skin fit's re-solve on problems the tool dumped (`fit --dump-problem`), for the side by
//! side with libigl (issue 27; `benches/peer/compare.py` runs both in turns and prints the
//! ratios): for each folder in `PICCHAR_PROBLEMS` (separated as `PATH` is), the
//! factorisation of its energy for its pinned vertices and one re-solve for their targets.
//! The solution is written beside the problem (`solution-rust.txt`, x y per vertex) so that
//! the peer's can be checked against it, with the factor's size (`sizes-rust.json`): the
//! time to read it twice from memory bounds a large problem's re-solve, at the read
//! bandwidth timed here too (a buffer far larger than the caches summed on two threads, as
//! the solve reads).
//!
//! ```text
//! PICCHAR_PROBLEMS=/tmp/char1-18k cargo bench --bench peer
//! ```

use bevy::math::{Vec2, Vec3};
use bevy_picture_character::core::{
    deform::skin::{SkinEnergy, SkinMesh, SkinSystem},
    solve::REGULARISATION,
};
use criterion::{Criterion, criterion_group, criterion_main};
use serde::Deserialize;
use std::hint::black_box;
use std::path::Path;

/// `constraints.json` as the tool writes it.
#[derive(Deserialize)]
struct Constraints {
    energy: String,
    regularisation: f64,
    pinned: Vec<u32>,
    targets: Vec<[f32; 2]>,
}

/// A dumped problem: the mesh (`mesh.obj`: vertices, triangles and bridges as lines) and
/// its constraints.
struct Problem {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    bridges: Vec<[u32; 2]>,
    constraints: Constraints,
}

impl Problem {
    fn load(folder: &Path) -> Problem {
        let obj = std::fs::read_to_string(folder.join("mesh.obj")).expect("mesh.obj");
        let (mut positions, mut triangles, mut bridges) = (Vec::new(), Vec::new(), Vec::new());
        for line in obj.lines() {
            let mut words = line.split_whitespace();
            let kind = words.next();
            let values: Vec<&str> = words.collect();
            // OBJ counts vertices from 1.
            let indices = || {
                values
                    .iter()
                    .map(|w| w.parse::<u32>().ok().and_then(|i| i.checked_sub(1)))
                    .map(|i| i.expect("a vertex index, counted from 1"))
            };
            match kind {
                Some("v") => positions.push(Vec3::from_array(exactly(
                    values.iter().map(|w| w.parse().expect("a coordinate")),
                ))),
                Some("f") => triangles.push(exactly(indices())),
                Some("l") => bridges.push(exactly(indices())),
                _ => {}
            }
        }
        let count = positions.len() as u32;
        assert!(
            triangles
                .iter()
                .flatten()
                .chain(bridges.iter().flatten())
                .all(|&v| v < count),
            "{}: an index past the last vertex",
            folder.display()
        );
        let json = std::fs::read(folder.join("constraints.json")).expect("constraints.json");
        let constraints: Constraints = serde_json::from_slice(&json).expect("the constraints");
        assert_eq!(
            constraints.energy,
            SkinEnergy::ScaleFree.name(),
            "{}: only the scale-free energy is compared",
            folder.display()
        );
        assert_eq!(
            constraints.regularisation,
            REGULARISATION,
            "{}: dumped by another version",
            folder.display()
        );
        Problem {
            positions,
            triangles,
            bridges,
            constraints,
        }
    }
}

/// A line's values, which must be N.
fn exactly<T: std::fmt::Debug, const N: usize>(values: impl Iterator<Item = T>) -> [T; N] {
    let values: Vec<T> = values.collect();
    values
        .try_into()
        .unwrap_or_else(|v: Vec<T>| panic!("{N} values on a line, not {v:?}"))
}

/// The buffer whose reading times the memory's bandwidth, and its benchmark.
const READ_BYTES: usize = 1 << 29;
const READ_BENCH: &str = "read bandwidth";

fn peer(c: &mut Criterion) {
    let Some(folders) = std::env::var_os("PICCHAR_PROBLEMS") else {
        eprintln!("PICCHAR_PROBLEMS unset: nothing to time");
        return;
    };
    let buffer = vec![1u64; READ_BYTES / 8];
    let (left, right) = buffer.split_at(buffer.len() / 2);
    let sum = |half: &[u64]| half.iter().fold(0u64, |a, &b| a.wrapping_add(b));
    c.bench_function(READ_BENCH, |b| {
        b.iter(|| rayon::join(|| sum(black_box(left)), || sum(black_box(right))))
    });
    drop(buffer);
    for folder in std::env::split_paths(&folders) {
        time_problem(c, &folder);
    }
}

fn time_problem(c: &mut Criterion, folder: &Path) {
    let problem = Problem::load(folder);
    let mesh = SkinMesh {
        positions: &problem.positions,
        triangles: &problem.triangles,
        bridges: &problem.bridges,
    };
    let pinned = &problem.constraints.pinned;
    let targets: Vec<Vec2> = problem
        .constraints
        .targets
        .iter()
        .map(|&[x, y]| Vec2::new(x, y))
        .collect();
    let name = folder.file_name().expect("a folder").to_string_lossy();
    let mut group = c.benchmark_group(format!("peer, {name}"));
    group.sample_size(10);
    let factor = || SkinSystem::factor(&mesh, SkinEnergy::ScaleFree, pinned);
    group.bench_function("factor", |b| b.iter(factor));
    let system = factor().expect("the problem factors");
    group.bench_function("re-solve", |b| {
        b.iter(|| system.solve(black_box(&targets), &[]))
    });
    group.finish();
    let solution = system.solve(&targets, &[]).expect("a solution");
    let text: String = solution
        .iter()
        .map(|p| format!("{} {}\n", p.x, p.y))
        .collect();
    std::fs::write(folder.join("solution-rust.txt"), text).expect("the solution written");
    let sizes = serde_json::json!({
        "factor_bytes": system.factor_bytes(),
        "read_bench": READ_BENCH,
        "read_bytes": READ_BYTES,
    });
    std::fs::write(folder.join("sizes-rust.json"), sizes.to_string()).expect("the sizes written");
}

criterion_group!(benches, peer);
criterion_main!(benches);
