//! Unfolding what the skin fit left folded. The scale-free step is linear: where the outline
//! asks a part of the mesh to bend further than its triangles can follow (a face band
//! between pigtails, an armpit under a raised arm, a hand's drawn fingers), some
//! front-facing triangles come out turned over, and no quadratic energy forbids it.
//!
//! So the vertices around the folds are moved one at a time, the others held — the local
//! untangling of Freitag and Plassmann 2000 ("Local optimization-based simplicial mesh
//! untangling and improvement"). With its neighbours held, each triangle round a vertex
//! asks the vertex to stay on one side of the line through its opposite edge, so the places
//! where no triangle round it is folded are a convex polygon (the kernel of its star):
//!
//! * where there is such a place, the vertex moves to the nearest (a small projection in
//!   the plane), with every folded triangle given back a share of its rest area and every
//!   triangle that faced the right way left at least that share (or what it had, if less);
//! * where there is none, it steps up the area of its smallest front-facing triangle (the
//!   ascent of Freitag and Plassmann's untangling objective, the largest smallest area),
//!   if that folds no more of them: the tangle loosens for its neighbours to undo. (Solving
//!   that small linear programme exactly, by trying every corner, was slower on the
//!   project's test drawings and, moving vertices farther, lost more of the outline's
//!   coverage; see docs/findings.md.)
//!
//! Free vertices move in the plane within the reach of their edges; silhouette vertices
//! that no correspondence pins slide along the contour between their neighbours on the
//! loop, so the outline stays where it is. No move folds more triangles round a vertex
//! than there were, so the count never rises; sweeps reach a ring further whenever one
//! unfolds nothing, and stop after [`STALLS`] such in a row. A vertex whose nearest allowed
//! place is out of its reach, or outside the outline, stays where it is (the step up its
//! smallest area is only for a vertex with no allowed place at all).

use crate::core::contour::ContourLoop;
use crate::core::geometry::twice_signed_area_of;
use crate::core::point_grid::PointGrid;
use bevy::math::Vec2;

/// The most sweeps over the vertices near folds: more than the project's test drawings
/// need, whose folds stop falling before the last (see docs/findings.md).
pub const SWEEPS: usize = 16;

/// Sweeps in a row that unfold nothing, each reaching a ring further, before the sweeps
/// stop. On the project's test drawings the sweeps past that point unfolded nothing and
/// took a large share of the stage's time, and stopping there left the folded fractions
/// about as they were (see docs/findings.md).
pub const STALLS: usize = 2;

/// The share of its rest area (in the fitted scale) a folded triangle is given back: one
/// squeezed to nothing would be unfolded in name only.
const KEPT_AREA: f32 = 0.05;

/// The grid's cell size (pixels) for the contour point nearest a vertex outside.
const GRID_CELL: f32 = 8.0;

/// How many places either way along the contour a sliding silhouette vertex tries, each
/// half the contour's spacing apart; it slides no farther than that from where the fit put
/// it.
const SLIDE_STEPS: usize = 8;

/// How a vertex may move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Freedom {
    Fixed,
    /// Anywhere in the picture's plane.
    Free,
    /// Along the contour, between where its neighbours on the silhouette loop are (taken
    /// forward round the loop, from `previous` to `next`).
    Along {
        previous: u32,
        next: u32,
    },
    /// With the other vertices of one of `groups` (the ends of bridges between pieces, that
    /// would tear apart if one moved alone), by the same step, anywhere in the plane.
    Together(usize),
}

/// The contour that silhouette vertices slide along, measured once.
pub struct Track<'a> {
    contour: &'a ContourLoop,
    arc: Vec<f32>,
    perimeter: f32,
    step: f32,
    grid: PointGrid<'a>,
}

impl<'a> Track<'a> {
    pub fn new(contour: &'a ContourLoop) -> Self {
        let arc = contour.arc_lengths();
        let perimeter = contour.perimeter();
        let step = 0.5 * perimeter / contour.points.len().max(1) as f32;
        let all: Vec<u32> = (0..contour.points.len() as u32).collect();
        Track {
            contour,
            arc,
            perimeter,
            step,
            grid: PointGrid::new(&contour.points, &all, GRID_CELL),
        }
    }

    /// How far `p` is from the nearest of the contour's points.
    fn distance(&self, p: Vec2) -> f32 {
        self.grid.nearest(p, i64::MAX).map_or(f32::INFINITY, |i| {
            self.contour.points[i as usize].distance(p)
        })
    }

    /// The point at arc length `s` (taken round the loop).
    fn at(&self, s: f32) -> Vec2 {
        let points = &self.contour.points;
        let s = s.rem_euclid(self.perimeter.max(f32::MIN_POSITIVE));
        let i = self.arc.partition_point(|&a| a <= s).saturating_sub(1);
        let (a, b) = (points[i], points[(i + 1) % points.len()]);
        let length = a.distance(b);
        if length > 0.0 {
            a.lerp(b, ((s - self.arc[i]) / length).clamp(0.0, 1.0))
        } else {
            a
        }
    }
}

/// How the vertices may move: each vertex's freedom, the contour those that slide slide
/// along, and the groups that move together.
#[derive(Clone, Copy)]
pub struct Moves<'a> {
    pub freedom: &'a [Freedom],
    pub track: &'a Track<'a>,
    pub groups: &'a [Vec<u32>],
}

/// What the sweeps did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Untangled {
    /// Folded front-facing triangles before and after.
    pub folded_before: usize,
    pub folded_after: usize,
    pub sweeps: usize,
}

/// Moves the vertices of `fitted` as `freedom` allows (a vertex that slides is at arc
/// length `arc[v]` on `track`) so that the front-facing triangles — those `rest` says face
/// the viewer — face it in `fitted` too, where the sweeps can. A free vertex moves
/// only to places `inside` the outline, or if it is outside, no farther from the contour:
/// unfolding must not spill the mesh across a hollow.
pub fn untangle(
    (rest, triangles): (&RestFacing, &[[u32; 3]]),
    fitted: &mut [Vec2],
    moves: &Moves,
    arc: &mut [f32],
    inside: impl Fn(Vec2) -> bool,
) -> Untangled {
    let Moves {
        freedom,
        track,
        groups,
    } = *moves;
    assert!(
        rest.star.offsets.len() == fitted.len() + 1
            && rest.facing.len() == triangles.len()
            && freedom.len() == fitted.len()
            && arc.len() == fitted.len(),
        "the rest facing of these triangles, one freedom and arc length per vertex"
    );
    // A triangle facing the viewer at rest, of doubled area `area` toward it now.
    let folds = |t: usize, area: f32| rest.facing[t] < 0.0 && area >= 0.0;
    let is_folded = |p: &[Vec2], t: usize| folds(t, twice_signed_area_of(p, triangles[t]));
    let mut sweeps = 0;
    let mut reach = 1;
    let mut stalled = 0;
    // When each vertex last moved and was last looked at (a count of looks): a vertex
    // whose triangles have not changed since it was looked at would stay where it is.
    let home = arc.to_vec();
    let mut clock = 0usize;
    let mut moved = vec![0usize; fitted.len()];
    let mut looked = vec![0usize; fitted.len()];
    // One look at every triangle: those folded, and the fitted mesh's scale against the
    // rest's for the areas a folded one is given back.
    let mut folded = Vec::new();
    let mut fitted_total = 0.0;
    for (t, &tri) in triangles.iter().enumerate() {
        let area = twice_signed_area_of(fitted, tri);
        fitted_total += area.abs();
        if folds(t, area) {
            folded.push(t);
        }
    }
    let mesh = Facing {
        rest,
        triangles,
        // KEPT_AREA times the scale, then times each rest area: the kept areas as they were
        // when each was found from its own product, to the last bit.
        kept_share: KEPT_AREA * (fitted_total / rest.total.max(f32::MIN_POSITIVE)),
    };
    let folded_before = folded.len();
    while !folded.is_empty() && sweeps < SWEEPS && stalled < STALLS {
        sweeps += 1;
        // The vertices this sweep moves.
        let mut moved_now: Vec<u32> = Vec::new();
        let mut group_seen = vec![false; groups.len()];
        // A place a free vertex may go to: inside the outline, or if it is outside, no
        // farther from the contour.
        let may_go = |from: Vec2, to: Vec2| {
            inside(to) || !inside(from) && track.distance(to) <= track.distance(from)
        };
        for v in mesh.rest.star.around(&folded, triangles, reach) {
            let i = v as usize;
            let neighbours = match freedom[i] {
                Freedom::Fixed => continue,
                Freedom::Together(g) => {
                    if !std::mem::replace(&mut group_seen[g], true)
                        && let Some(step) = mesh.group_step(&groups[g], fitted)
                        && groups[g].iter().all(|&u| {
                            let p = fitted[u as usize];
                            may_go(p, p + step)
                        })
                    {
                        clock += 1;
                        for &u in &groups[g] {
                            fitted[u as usize] += step;
                            moved[u as usize] = clock;
                            moved_now.push(u);
                        }
                    }
                    continue;
                }
                Freedom::Free => [v, v],
                Freedom::Along { previous, next } => [previous, next],
            };
            let unchanged = looked[i] > 0
                && mesh
                    .rest
                    .star
                    .of(v)
                    .iter()
                    .flat_map(|&t| triangles[t as usize])
                    .chain(neighbours)
                    .all(|w| moved[w as usize] < looked[i]);
            if unchanged {
                continue;
            }
            clock += 1;
            looked[i] = clock;
            let constraints = mesh.constraints(v, fitted);
            let place = match freedom[i] {
                Freedom::Along { previous, next } => constraints
                    .best_slide(
                        track,
                        arc[i],
                        home[i],
                        (arc[previous as usize], arc[next as usize]),
                    )
                    .map(|s| {
                        arc[i] = s;
                        track.at(s)
                    }),
                _ => constraints.best_place().filter(|&p| may_go(fitted[i], p)),
            };
            if let Some(place) = place {
                fitted[i] = place;
                clock += 1;
                moved[i] = clock;
                moved_now.push(v);
            }
        }
        let before = folded.len();
        // Only a triangle with a corner that moved can have turned: those and the ones
        // folded before are all that need looking at again (the same list a look at every
        // triangle gives, in the same order, for a small part of its time on a large mesh).
        let mut again = folded;
        for &v in &moved_now {
            again.extend(mesh.rest.star.of(v).iter().map(|&t| t as usize));
        }
        again.sort_unstable();
        again.dedup();
        again.retain(|&t| is_folded(fitted, t));
        folded = again;
        if folded.len() >= before {
            reach += 1;
            stalled += 1;
        } else {
            stalled = 0;
        }
    }
    Untangled {
        folded_before,
        folded_after: folded.len(),
        sweeps,
    }
}

/// The posed mesh as the sweeps see it before any fit: which way each triangle faces at
/// rest and how large it is there, and each vertex's triangles. None of it changes in a
/// session (its fits all start from the same posed mesh), so a session finds it once.
pub struct RestFacing {
    /// −1 toward the viewer, +1 away, 0 for a triangle with no area.
    facing: Vec<f32>,
    /// Twice each triangle's area at rest, unsigned.
    areas: Vec<f32>,
    /// Their sum.
    total: f32,
    star: Star,
}

impl RestFacing {
    /// The mesh of `triangles` with its vertices at `rest` (the fitting view's pixels).
    pub fn new(rest: &[Vec2], triangles: &[[u32; 3]]) -> RestFacing {
        let signed: Vec<f32> = triangles
            .iter()
            .map(|&t| twice_signed_area_of(rest, t))
            .collect();
        RestFacing {
            facing: signed
                .iter()
                .map(|&a| if a == 0.0 { 0.0 } else { a.signum() })
                .collect(),
            total: signed.iter().map(|a| a.abs()).sum(),
            areas: signed.into_iter().map(f32::abs).collect(),
            star: Star::new(rest.len(), triangles),
        }
    }
}

/// The mesh as one fit's sweeps see it: its rest facing, and the share of its rest area a
/// folded triangle is given back, in the fitted scale.
struct Facing<'a> {
    rest: &'a RestFacing,
    triangles: &'a [[u32; 3]],
    kept_share: f32,
}

impl Facing<'_> {
    /// The area (doubled) triangle `t` is given back, or left, at the least.
    fn kept(&self, t: usize) -> f32 {
        self.kept_share * self.rest.areas[t]
    }

    /// The step that moves every vertex of `group` best, as [`Constraints::best_place`]
    /// moves one: what each one's triangles ask, taken in the step (x = p + step). A group
    /// two of whose vertices share a triangle is not moved (that triangle's area is not what
    /// each alone would say).
    fn group_step(&self, group: &[u32], fitted: &[Vec2]) -> Option<Vec2> {
        let mut seen: Vec<u32> = group
            .iter()
            .flat_map(|&u| self.rest.star.of(u))
            .copied()
            .collect();
        let count = seen.len();
        seen.sort_unstable();
        seen.dedup();
        if seen.len() < count {
            return None;
        }
        let mut step = Constraints {
            here: Vec2::ZERO,
            sides: Vec::new(),
            areas: Vec::new(),
            reach: f32::INFINITY,
        };
        for &u in group {
            let one = self.constraints(u, fitted);
            let p = one.here;
            step.sides
                .extend(one.sides.iter().map(|&(n, c)| (n, c - n.dot(p))));
            step.areas
                .extend(one.areas.iter().map(|&(g, h)| (g, h + g.dot(p))));
            step.reach = step.reach.min(one.reach);
        }
        step.best_place()
    }

    /// What the triangles round `v` ask of its place, the others where they are.
    fn constraints(&self, v: u32, fitted: &[Vec2]) -> Constraints {
        let here = fitted[v as usize];
        let mut sides = Vec::new();
        let mut areas = Vec::new();
        let mut reach: f32 = 0.0;
        for &t in self.rest.star.of(v) {
            let tri = self.triangles[t as usize];
            let s = self.rest.facing[t as usize];
            if s == 0.0 {
                continue;
            }
            let k = tri
                .iter()
                .position(|&c| c == v)
                .expect("a star's triangle has its vertex");
            let (i, j) = (
                fitted[tri[(k + 1) % 3] as usize],
                fitted[tri[(k + 2) % 3] as usize],
            );
            reach = reach.max(here.distance(i)).max(here.distance(j));
            // The triangle (v, i, j) in its cyclic order: twice its area is i×j + v·m, with
            // m = ((i − j).y, −(i − j).x); toward its rest facing s, s·(i×j + v·m).
            let d = i - j;
            let m = Vec2::new(d.y, -d.x);
            let (g, h) = (s * m, s * i.perp_dot(j));
            if s < 0.0 {
                areas.push((g, h));
            }
            // It must keep at least `least` toward its facing: g·v + h ≥ least. A
            // back-facing triangle already turned over is not the viewer's concern.
            let now = g.dot(here) + h;
            let least = if now > 0.0 {
                now.min(self.kept(t as usize))
            } else if s < 0.0 {
                self.kept(t as usize)
            } else {
                continue;
            };
            let length = g.length();
            if length > 1e-9 {
                sides.push((-g / length, (h - least) / length));
            }
        }
        Constraints {
            here,
            sides,
            areas,
            reach,
        }
    }
}

/// What the triangles round one vertex ask of its place.
struct Constraints {
    here: Vec2,
    /// Half-planes n·x ≤ c (n of unit length) where every triangle faces the right way.
    sides: Vec<(Vec2, f32)>,
    /// The front-facing triangles' doubled areas toward the viewer, g·x + h.
    areas: Vec<(Vec2, f32)>,
    /// The longest edge from the vertex: no move goes farther.
    reach: f32,
}

impl Constraints {
    fn allows(&self, x: Vec2) -> bool {
        const SLACK: f32 = 1e-4;
        self.sides.iter().all(|&(n, c)| n.dot(x) <= c + SLACK)
    }

    fn worst(&self, x: Vec2) -> f32 {
        self.areas
            .iter()
            .map(|&(g, h)| g.dot(x) + h)
            .fold(f32::INFINITY, f32::min)
    }

    /// Whether the vertex is where it should stay: allowed, and nothing round it folded (the
    /// slack of [`Constraints::allows`] could let a sliver pass).
    fn settled(&self) -> bool {
        self.allows(self.here) && self.folded(self.here) == 0
    }

    fn folded(&self, x: Vec2) -> usize {
        self.areas
            .iter()
            .filter(|&&(g, h)| g.dot(x) + h <= 0.0)
            .count()
    }

    /// Whether `x` is a better place than where the vertex is, where no place is allowed:
    /// its smallest front triangle larger, and no more of them folded.
    fn loosens(&self, x: Vec2) -> bool {
        self.worst(x) > self.worst(self.here) && self.folded(x) <= self.folded(self.here)
    }

    /// The new place of a vertex free in the plane, if it should move.
    fn best_place(&self) -> Option<Vec2> {
        if self.settled() {
            return None;
        }
        // An allowed place beyond reach is no place to go: the tangle is not this vertex's
        // to undo, and a far move would drag its triangles off the outline.
        self.nearest_allowed()
            .or_else(|| self.widest_worst())
            .filter(|p| p.distance(self.here) <= self.reach)
    }

    /// The new arc length of a vertex sliding along `track` from `at`, between `after` and
    /// `before`, if it should move: the nearest allowed of the places tried, or where none
    /// is allowed, the one that loosens most.
    fn best_slide(&self, track: &Track, at: f32, home: f32, between: (f32, f32)) -> Option<f32> {
        if self.settled() {
            return None;
        }
        let (after, before) = between;
        let perimeter = track.perimeter;
        let room = |s: f32| (s - after).rem_euclid(perimeter);
        let span = room(before);
        // Each try stays within the slide's reach of where the fit put the vertex: sliding
        // farther bunches the silhouette and cuts across the outline's bends.
        let from_home =
            |s: f32| ((s - home + 0.5 * perimeter).rem_euclid(perimeter) - 0.5 * perimeter).abs();
        let tries: Vec<f32> = (1..=SLIDE_STEPS)
            .flat_map(|k| [k as f32, -(k as f32)])
            .map(|k| at + k * track.step)
            .filter(|&s| room(s) > 0.0 && room(s) < span)
            .filter(|&s| from_home(s) <= SLIDE_STEPS as f32 * track.step)
            .collect();
        if let Some(&s) = tries.iter().find(|&&s| self.allows(track.at(s))) {
            return Some(s);
        }
        tries
            .into_iter()
            .filter(|&s| self.loosens(track.at(s)))
            .max_by(|&a, &b| self.worst(track.at(a)).total_cmp(&self.worst(track.at(b))))
    }

    /// The allowed place nearest where the vertex is. It lies on one side's line, or at a
    /// corner where two lines meet: every candidate is tried (a vertex has a handful).
    fn nearest_allowed(&self) -> Option<Vec2> {
        let p = self.here;
        let mut candidates = Vec::new();
        for (a, &(n, c)) in self.sides.iter().enumerate() {
            candidates.push(p - n * (n.dot(p) - c));
            for &(m, e) in &self.sides[a + 1..] {
                candidates.extend(meet((n, c), (m, e)));
            }
        }
        candidates
            .into_iter()
            .filter(|&x| x.is_finite() && self.allows(x))
            .min_by(|a, b| a.distance_squared(p).total_cmp(&b.distance_squared(p)))
    }

    /// A step up the smallest front triangle's area, if it loosens the tangle: along the
    /// mean gradient of the triangles within a hair of the smallest (the ascent direction
    /// of the max-min when one or two are active), as far as helps, up to `reach`.
    fn widest_worst(&self) -> Option<Vec2> {
        let worst = self.worst(self.here);
        let hair = 1e-3 * worst.abs().max(1e-6);
        let ascent: Vec2 = self
            .areas
            .iter()
            .filter(|&&(g, h)| g.dot(self.here) + h <= worst + hair)
            .map(|&(g, _)| g)
            .sum();
        let direction = ascent.try_normalize()?;
        (0..STEP_HALVINGS)
            .map(|k| self.here + direction * (self.reach * 0.5f32.powi(k as i32 + 1)))
            .filter(|&x| self.loosens(x))
            .max_by(|&a, &b| self.worst(a).total_cmp(&self.worst(b)))
    }
}

/// How many step lengths the ascent tries, each half the one before.
const STEP_HALVINGS: usize = 8;

/// Where the lines n·x = c and m·x = e meet, unless they are parallel.
fn meet((n, c): (Vec2, f32), (m, e): (Vec2, f32)) -> Option<Vec2> {
    let det = n.perp_dot(m);
    (det.abs() > 1e-9).then(|| Vec2::new(c * m.y - e * n.y, n.x * e - m.x * c) / det)
}

/// Each vertex's triangles, and the vertices near a set of triangles.
struct Star {
    offsets: Vec<usize>,
    triangles: Vec<u32>,
}

impl Star {
    fn new(vertex_count: usize, triangles: &[[u32; 3]]) -> Star {
        let mut offsets = vec![0; vertex_count + 1];
        for tri in triangles {
            for &v in tri {
                offsets[v as usize + 1] += 1;
            }
        }
        for v in 0..vertex_count {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        let mut members = vec![0; offsets[vertex_count]];
        for (t, tri) in triangles.iter().enumerate() {
            for &v in tri {
                members[fill[v as usize]] = t as u32;
                fill[v as usize] += 1;
            }
        }
        Star {
            offsets,
            triangles: members,
        }
    }

    fn of(&self, v: u32) -> &[u32] {
        &self.triangles[self.offsets[v as usize]..self.offsets[v as usize + 1]]
    }

    /// The corners of `seeds` and every vertex within `reach − 1` triangles of them, in
    /// increasing order.
    fn around(&self, seeds: &[usize], triangles: &[[u32; 3]], reach: usize) -> Vec<u32> {
        let mut near = vec![false; self.offsets.len() - 1];
        let mut found: Vec<u32> = Vec::new();
        for &t in seeds {
            for v in triangles[t] {
                if !std::mem::replace(&mut near[v as usize], true) {
                    found.push(v);
                }
            }
        }
        let mut ring = 0..found.len();
        for _ in 1..reach {
            let next = found.len();
            for k in ring {
                for &t in self.of(found[k]) {
                    for w in triangles[t as usize] {
                        if !std::mem::replace(&mut near[w as usize], true) {
                            found.push(w);
                        }
                    }
                }
            }
            ring = next..found.len();
        }
        found.sort_unstable();
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fan of six front-facing triangles round vertex 0, radius 10 (picture coordinates:
    /// clockwise on screen faces the viewer).
    fn fan() -> (Vec<Vec2>, Vec<[u32; 3]>) {
        let mut rest = vec![Vec2::ZERO];
        rest.extend(
            (0..6).map(|k| Vec2::from_angle(k as f32 * std::f32::consts::TAU / 6.0) * 10.0),
        );
        let triangles = (0..6u32).map(|k| [0, 1 + (k + 1) % 6, 1 + k]).collect();
        (rest, triangles)
    }

    fn contour_square() -> ContourLoop {
        ContourLoop {
            points: vec![
                Vec2::new(-20.0, -20.0),
                Vec2::new(20.0, -20.0),
                Vec2::new(20.0, 20.0),
                Vec2::new(-20.0, 20.0),
            ],
        }
    }

    fn free_centre() -> Vec<Freedom> {
        let mut freedom = vec![Freedom::Fixed; 7];
        freedom[0] = Freedom::Free;
        freedom
    }

    /// Untangles a mesh with no groups and nothing sliding.
    fn untangle_alone(
        (rest, triangles): (&[Vec2], &[[u32; 3]]),
        fitted: &mut [Vec2],
        freedom: &[Freedom],
        contour: &ContourLoop,
        inside: impl Fn(Vec2) -> bool,
    ) -> Untangled {
        let moves = Moves {
            freedom,
            track: &Track::new(contour),
            groups: &[],
        };
        untangle(
            (&RestFacing::new(rest, triangles), triangles),
            fitted,
            &moves,
            &mut vec![0.0; rest.len()],
            inside,
        )
    }

    #[test]
    fn a_vertex_pushed_past_its_ring_is_brought_back_just_inside_it() {
        let (rest, triangles) = fan();
        assert!(
            triangles
                .iter()
                .all(|&t| twice_signed_area_of(&rest, t) < 0.0)
        );
        let mut fitted = rest.clone();
        fitted[0] = Vec2::new(14.0, 3.0);
        let contour = contour_square();
        let result = untangle_alone(
            (&rest, &triangles),
            &mut fitted,
            &free_centre(),
            &contour,
            |_| true,
        );
        assert!(result.folded_before > 0);
        assert_eq!(result.folded_after, 0);
        // The nearest place that leaves every triangle a share of its area: inside the
        // ring, near where it was pushed out.
        let centre = fitted[0];
        assert!(centre.length() < 10.0 && centre.x > 5.0, "{centre}");
        assert!(fitted[1..] == rest[1..]);
        assert!(
            triangles
                .iter()
                .all(|&t| twice_signed_area_of(&fitted, t) < 0.0)
        );
    }

    #[test]
    fn where_no_place_gives_back_enough_area_the_smallest_triangle_grows() {
        // Areas x, 0.1 − x, 1 + y and 1 − y: no place gives the first two the area 1 each
        // asks; from (5, 0) the second is folded, and the step up its area goes left.
        let areas = vec![
            (Vec2::X, 0.0),
            (-Vec2::X, 0.1),
            (Vec2::Y, 1.0),
            (-Vec2::Y, 1.0),
        ];
        let constraints = Constraints {
            here: Vec2::new(5.0, 0.0),
            sides: areas
                .iter()
                .map(|&(g, h)| (-g / g.length(), (h - 1.0) / g.length()))
                .collect(),
            areas,
            reach: 10.0,
        };
        assert_eq!(constraints.nearest_allowed(), None);
        assert_eq!(constraints.folded(constraints.here), 1);
        let place = constraints.best_place().expect("a looser place");
        assert!(place.x < 5.0 && place.y == 0.0, "{place}");
        assert!(constraints.worst(place) > constraints.worst(constraints.here));
        assert!(constraints.folded(place) <= 1);
        assert!(place.distance(constraints.here) <= constraints.reach);
    }

    #[test]
    fn a_silhouette_vertex_slides_along_the_contour_to_unfold() {
        // The contour's bottom edge runs from (20, 20) at arc length 80 to (−20, 20) at 120.
        let contour = contour_square().resampled(2.0);
        let track = Track::new(&contour);
        // Corner 1 slides on the bottom edge; the opposite edge's line, y = x + 10, meets it
        // at x = 10, and at rest corner 1 is left of it.
        let rest = [
            Vec2::new(0.0, 10.0),
            Vec2::new(4.0, 20.0),
            Vec2::new(5.0, 15.0),
        ];
        let triangles = [[0, 1, 2]];
        assert!(twice_signed_area_of(&rest, triangles[0]) < 0.0);
        let mut arc = [0.0, 86.0, 0.0];
        let mut fitted = [rest[0], track.at(86.0), rest[2]];
        assert!(fitted[1].distance(Vec2::new(14.0, 20.0)) < 1e-3);
        assert!(twice_signed_area_of(&fitted, triangles[0]) > 0.0);
        // Its neighbours on the loop are corners 0 and 2, at 80 and 110.
        arc[0] = 80.0;
        arc[2] = 110.0;
        let freedom = [
            Freedom::Fixed,
            Freedom::Along {
                previous: 0,
                next: 2,
            },
            Freedom::Fixed,
        ];
        let result = untangle(
            (&RestFacing::new(&rest, &triangles), &triangles),
            &mut fitted,
            &Moves {
                freedom: &freedom,
                track: &track,
                groups: &[],
            },
            &mut arc,
            |_| true,
        );
        assert_eq!(result.folded_after, 0, "{result:?}");
        // Just past x = 10, on the contour.
        assert!(arc[1] > 90.0 && arc[1] < 95.0, "{}", arc[1]);
        assert!(fitted[1].distance(track.at(arc[1])) < 1e-4);
        assert!(fitted[1].y == 20.0);
    }

    #[test]
    fn bridged_vertices_move_by_one_step() {
        // Two fans, the second 100 px to the right, their centres tied by a bridge and both
        // pushed out past their rings.
        let (one, one_triangles) = fan();
        let rest: Vec<Vec2> = one
            .iter()
            .copied()
            .chain(one.iter().map(|&p| p + Vec2::new(100.0, 0.0)))
            .collect();
        let triangles: Vec<[u32; 3]> = one_triangles
            .iter()
            .copied()
            .chain(one_triangles.iter().map(|t| t.map(|v| v + 7)))
            .collect();
        let mut fitted = rest.clone();
        fitted[0] += Vec2::new(14.0, 3.0);
        fitted[7] += Vec2::new(14.0, 3.0);
        let mut freedom = vec![Freedom::Fixed; 14];
        freedom[0] = Freedom::Together(0);
        freedom[7] = Freedom::Together(0);
        let contour = contour_square();
        let result = untangle(
            (&RestFacing::new(&rest, &triangles), &triangles),
            &mut fitted,
            &Moves {
                freedom: &freedom,
                track: &Track::new(&contour),
                groups: &[vec![0, 7]],
            },
            &mut [0.0; 14],
            |_| true,
        );
        assert!(result.folded_before > 0);
        assert_eq!(result.folded_after, 0, "{result:?}");
        let (a, b) = (fitted[0] - rest[0], fitted[7] - rest[7]);
        assert!(a.distance(b) < 1e-4, "{a} against {b}");
    }

    #[test]
    fn a_vertex_does_not_leave_the_outline_to_unfold() {
        let (rest, triangles) = fan();
        let mut fitted = rest.clone();
        fitted[0] = Vec2::new(14.0, 3.0);
        let pushed = fitted[0];
        let contour = contour_square().resampled(2.0);
        // Only x < 5 is inside the outline: the centre's allowed places are not, and they
        // are farther from the contour (x = 20) than where it was pushed.
        let result = untangle_alone(
            (&rest, &triangles),
            &mut fitted,
            &free_centre(),
            &contour,
            |p| p.x < 5.0,
        );
        assert_eq!(fitted[0], pushed);
        assert_eq!(result.folded_after, result.folded_before);
    }

    #[test]
    fn nothing_moves_when_nothing_is_folded() {
        let (rest, triangles) = fan();
        let mut fitted: Vec<Vec2> = rest.iter().map(|&p| p * 2.0 + Vec2::X).collect();
        let before = fitted.clone();
        let contour = contour_square();
        let freedom = [Freedom::Free; 7];
        let result = untangle_alone((&rest, &triangles), &mut fitted, &freedom, &contour, |_| {
            true
        });
        assert_eq!(result.sweeps, 0);
        assert_eq!(fitted, before);
    }

    #[test]
    fn lines_meet_where_both_hold() {
        let x = meet((Vec2::X, 3.0), (Vec2::new(1.0, 1.0), 5.0)).unwrap();
        assert!(x.distance(Vec2::new(3.0, 2.0)) < 1e-6, "{x}");
        assert_eq!(meet((Vec2::X, 0.0), (Vec2::X * 2.0, 1.0)), None);
    }
}
