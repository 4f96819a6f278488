//! Binary tree -> W-wide nodes, and leaves -> packed triangle groups.
//!
//! Each wide node starts from the two children of a binary node and
//! repeatedly opens the interior child with the largest surface area
//! until it has W children or only leaves (Embree's BVH-N collapse). Nodes
//! are emitted depth first, parent before children, so a reverse sweep
//! sees every child before its parent (refit relies on it). A binary leaf
//! of n triangles becomes ceil(n / M) consecutive groups, the last one
//! padded.

use super::build::{BinNode, BinaryTree};
use super::leaf::TriGroup;
use super::node::{ChildRef, Node};
use glam::Vec3;

pub(super) struct Packed<const W: usize, const M: usize> {
    pub nodes: Vec<Node<W>>,
    pub groups: Vec<TriGroup<M>>,
    /// Input index -> group * M + lane.
    pub slot_of: Vec<u32>,
}

pub(super) fn collapse<const W: usize, const M: usize>(tree: &BinaryTree, tris: &[[Vec3; 3]]) -> Packed<W, M> {
    use rayon::prelude::*;
    let mut c = Collapser::<W, M> { bin: &tree.nodes, nodes: Vec::new(), group_src: Vec::new() };
    if let Some(root) = tree.nodes.first() {
        if root.count > 0 {
            let mut n = Node::empty();
            n.set(0, root.bounds, c.leaf(root));
            c.nodes.push(n);
        } else {
            c.emit(0);
        }
    }
    let Collapser { nodes, group_src, .. } = c;
    let order = &tree.order;
    let groups: Vec<TriGroup<M>> = group_src
        .par_iter()
        .map(|&(first, count)| {
            let mut g = TriGroup::empty();
            for lane in 0..count as usize {
                let prim = order[first as usize + lane];
                g.set(lane, prim, &tris[prim as usize]);
            }
            g
        })
        .collect();
    let mut slot_of = vec![0u32; tris.len()];
    for (gi, &(first, count)) in group_src.iter().enumerate() {
        for lane in 0..count as usize {
            slot_of[order[first as usize + lane] as usize] = (gi * M + lane) as u32;
        }
    }
    Packed { nodes, groups, slot_of }
}

struct Collapser<'a, const W: usize, const M: usize> {
    bin: &'a [BinNode],
    nodes: Vec<Node<W>>,
    /// Per group: first position in the leaf order, triangle count.
    group_src: Vec<(u32, u32)>,
}

impl<const W: usize, const M: usize> Collapser<'_, W, M> {
    fn leaf(&mut self, b: &BinNode) -> ChildRef {
        let first_group = self.group_src.len();
        let count = b.count as usize;
        let groups = count.div_ceil(M);
        for g in 0..groups {
            let start = g * M;
            self.group_src.push((b.first + start as u32, (count - start).min(M) as u32));
        }
        ChildRef::leaf(first_group, groups)
    }

    /// Emits the wide node rooted at interior binary node `b`; returns its index.
    fn emit(&mut self, b: usize) -> usize {
        let first = self.bin[b].first as usize;
        let mut kids = [0usize; W];
        kids[0] = first;
        kids[1] = first + 1;
        let mut k = 2;
        while k < W {
            let widest = (0..k)
                .filter(|&i| self.bin[kids[i]].count == 0)
                .max_by(|&i, &j| self.bin[kids[i]].bounds.half_area().total_cmp(&self.bin[kids[j]].bounds.half_area()));
            let Some(i) = widest else { break };
            let c = self.bin[kids[i]].first as usize;
            kids[i] = c;
            kids[k] = c + 1;
            k += 1;
        }
        let index = self.nodes.len();
        self.nodes.push(Node::empty());
        for (slot, &kid) in kids[..k].iter().enumerate() {
            let node = self.bin[kid];
            let r = if node.count > 0 { self.leaf(&node) } else { ChildRef::node(self.emit(kid)) };
            self.nodes[index].set(slot, node.bounds, r);
        }
        index
    }
}
