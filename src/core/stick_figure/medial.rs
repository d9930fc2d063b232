//! The figure's medial axis as a tree: the grid thinned to lines one cell wide (Zhang and
//! Suen, "A Fast Parallel Algorithm for Thinning Digital Patterns", 1984), rooted at the
//! figure's far end, and pruned of the branches that only a wobble of the outline makes.
//!
//! A side branch is kept where it reaches past the body it leaves by at least the given
//! length: at a branching node `v` of radius `r(v)`, a branch whose farthest tip `t` lies an
//! arc `L` away reaches `L + r(t) − r(v)` beyond `v`'s outline (Shaked and Bruckstein's
//! "significance" of a medial branch, in its simplest form). A limb reaches its own length,
//! a bump of the outline about nothing.

use super::grid::Grid;
use std::collections::{HashSet, VecDeque};

/// The pruned medial tree, its nodes the skeleton's cells.
pub(super) struct MedialTree {
    /// The grid cell of each node.
    pub cell: Vec<usize>,
    /// Each node's parent, toward the root; `None` at the root.
    parent: Vec<Option<usize>>,
    /// Each node's kept children.
    children: Vec<Vec<usize>>,
    /// Arc length from the root, in cells.
    arc: Vec<f32>,
    /// Distance to the outside, in cells.
    pub radius: Vec<f32>,
    kept: Vec<bool>,
    /// How far each tip's branch reaches past the body at the node where it leaves a longer
    /// one (zero at other nodes): the significance that kept it in [`MedialTree::prune`].
    significance: Vec<f32>,
}

/// An end of the pruned tree: a head, a hand, a foot, or something else sticking out.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tip {
    pub node: usize,
    /// How far its branch reaches past the body it leaves, in cells.
    pub protrusion: f32,
}

impl MedialTree {
    /// The medial tree of `grid`, its side branches that reach less than `significance`
    /// cells past the body pruned. `None` where nothing is left of the figure.
    pub fn of(grid: &Grid, significance: f32) -> Option<MedialTree> {
        let skeleton = thin(grid);
        let start = (0..skeleton.len())
            .filter(|&c| skeleton[c])
            .max_by(|&a, &b| grid.radius[a].total_cmp(&grid.radius[b]))?;
        // Rooted at the far end of the skeleton from its thickest cell: that end is an end of
        // the figure (its farthest reach), never a bump.
        let first = spanning_tree(grid, &skeleton, start);
        let root = (0..first.cell.len())
            .max_by(|&a, &b| {
                let reach = |n: usize| first.arc[n] + first.radius[n];
                reach(a).total_cmp(&reach(b))
            })
            .map(|n| first.cell[n])?;
        let mut tree = spanning_tree(grid, &skeleton, root);
        tree.prune(significance);
        Some(tree)
    }

    /// The tree's ends, each with how far it sticks out: its branch's significance, so that
    /// a finger or a spur on an arm does not cut the arm's reach short.
    pub fn tips(&self) -> Vec<Tip> {
        (0..self.cell.len())
            .filter(|&n| self.kept[n] && self.degree(n) == 1)
            .map(|node| Tip {
                node,
                protrusion: self.significance[node],
            })
            .collect()
    }

    /// Where the paths from `a` and from `b` to `to` meet (the first node they share).
    pub fn meeting(&self, a: usize, b: usize, to: usize) -> usize {
        let from_a: HashSet<usize> = self.path(a, to).into_iter().collect();
        self.path(b, to)
            .into_iter()
            .find(|n| from_a.contains(n))
            .expect("every path along the tree reaches `to`")
    }

    /// The nodes from `from` to `to` along the tree, both included.
    pub fn path(&self, from: usize, to: usize) -> Vec<usize> {
        let up = |mut node: usize| {
            let mut chain = vec![node];
            while let Some(p) = self.parent[node] {
                chain.push(p);
                node = p;
            }
            chain
        };
        let (mut a, mut b) = (up(from), up(to));
        // Both chains end at the root: drop their common tail but for the meeting node.
        while a.len() > 1 && b.len() > 1 && a[a.len() - 2] == b[b.len() - 2] {
            a.pop();
            b.pop();
        }
        b.pop();
        a.extend(b.into_iter().rev());
        a
    }

    /// The arc length between neighbouring nodes `a` and `b`, in cells.
    pub fn step(&self, a: usize, b: usize) -> f32 {
        (self.arc[a] - self.arc[b]).abs()
    }

    fn neighbours(&self, node: usize) -> impl Iterator<Item = usize> + '_ {
        self.parent[node]
            .into_iter()
            .chain(self.children[node].iter().copied())
    }

    fn degree(&self, node: usize) -> usize {
        self.neighbours(node).count()
    }

    /// Removes every side branch that reaches less than `significance` past its node; the
    /// longest branch at each node goes on, to be judged where it is a side branch itself.
    /// Each kept branch's significance is given to the tip at its far end; the two ends of
    /// the longest line through the tree, never a side branch, are given its length.
    fn prune(&mut self, significance: f32) {
        let count = self.cell.len();
        let mut reach = vec![0.0f32; count];
        let mut far_tip: Vec<usize> = (0..count).collect();
        let order = self.breadth_first();
        for &node in order.iter().rev() {
            let branches: Vec<(usize, f32)> = self.children[node]
                .iter()
                .map(|&c| (c, self.step(node, c) + reach[c]))
                .collect();
            let Some(&(longest_child, longest)) =
                branches.iter().max_by(|a, b| a.1.total_cmp(&b.1))
            else {
                reach[node] = self.radius[node];
                continue;
            };
            let mut kept = Vec::with_capacity(branches.len());
            for (child, branch) in branches {
                let reaches = branch - self.radius[node];
                if child == longest_child {
                    kept.push(child);
                } else if branch == longest || reaches >= significance {
                    self.significance[far_tip[child]] = reaches;
                    kept.push(child);
                } else {
                    self.kept[child] = false;
                }
            }
            reach[node] = longest;
            far_tip[node] = far_tip[longest_child];
            self.children[node] = kept;
        }
        let root = order[0];
        self.significance[root] = reach[root];
        self.significance[far_tip[root]] = reach[root];
        for &node in &order {
            if let Some(p) = self.parent[node] {
                self.kept[node] &= self.kept[p];
            }
        }
    }

    fn breadth_first(&self) -> Vec<usize> {
        let root = (0..self.cell.len())
            .find(|&n| self.parent[n].is_none())
            .expect("a tree has a root");
        let mut order = vec![root];
        let mut next = 0;
        while next < order.len() {
            order.extend(self.children[order[next]].iter().copied());
            next += 1;
        }
        order
    }
}

/// The skeleton's cells reached from `root`, each linked to the cell it was reached from
/// (breadth first over the eight neighbours).
fn spanning_tree(grid: &Grid, skeleton: &[bool], root: usize) -> MedialTree {
    let mut node_of = vec![usize::MAX; skeleton.len()];
    let mut tree = MedialTree {
        cell: vec![root],
        parent: vec![None],
        children: vec![Vec::new()],
        arc: vec![0.0],
        radius: vec![grid.radius[root]],
        kept: vec![true],
        significance: vec![0.0],
    };
    node_of[root] = 0;
    let mut queue = VecDeque::from([0usize]);
    while let Some(node) = queue.pop_front() {
        let cell = tree.cell[node];
        for (next, length) in eight_neighbours(cell, grid.width) {
            if skeleton[next] && node_of[next] == usize::MAX {
                let child = tree.cell.len();
                node_of[next] = child;
                tree.cell.push(next);
                tree.parent.push(Some(node));
                tree.children.push(Vec::new());
                tree.arc.push(tree.arc[node] + length);
                tree.radius.push(grid.radius[next]);
                tree.kept.push(true);
                tree.significance.push(0.0);
                tree.children[node].push(child);
                queue.push_back(child);
            }
        }
    }
    tree
}

/// The eight neighbours of `cell` (the grid's border is empty, so every skeleton cell has
/// them) with the distance to each.
fn eight_neighbours(cell: usize, width: usize) -> [(usize, f32); 8] {
    let diagonal = std::f32::consts::SQRT_2;
    [
        (cell - width, 1.0),
        (cell + 1 - width, diagonal),
        (cell + 1, 1.0),
        (cell + 1 + width, diagonal),
        (cell + width, 1.0),
        (cell + width - 1, diagonal),
        (cell - 1, 1.0),
        (cell - 1 - width, diagonal),
    ]
}

/// Zhang and Suen's thinning: cells on the figure's edge are peeled, alternately from the
/// south-east and the north-west, wherever peeling neither ends a line nor breaks one.
fn thin(grid: &Grid) -> Vec<bool> {
    let width = grid.width;
    let mut on = grid.inside.clone();
    let mut remaining: Vec<usize> = (0..on.len()).filter(|&c| on[c]).collect();
    let mut peeled = Vec::new();
    loop {
        let mut changed = false;
        for south_east in [true, false] {
            peeled.clear();
            for &cell in &remaining {
                // Clockwise from north: P2 … P9 in Zhang and Suen's naming.
                let p = eight_neighbours(cell, width).map(|(n, _)| on[n]);
                let neighbours = p.iter().filter(|&&v| v).count();
                let transitions = (0..8).filter(|&i| !p[i] && p[(i + 1) % 8]).count();
                let (north, east, south, west) = (p[0], p[2], p[4], p[6]);
                let open = if south_east {
                    !(east && south && (north || west))
                } else {
                    !(north && west && (east || south))
                };
                if (2..=6).contains(&neighbours) && transitions == 1 && open {
                    peeled.push(cell);
                }
            }
            for &cell in &peeled {
                on[cell] = false;
            }
            changed |= !peeled.is_empty();
            remaining.retain(|&c| on[c]);
        }
        if !changed {
            return on;
        }
    }
}
