//! The warm-start tree of a design: which solved sample each sample starts from.
//!
//! The tree is built from the design alone (the sample inputs, normalised to [0, 1] per axis
//! by the design's min and max), so it does not depend on the number of workers, the
//! scheduling or the results:
//!
//! ```text
//!   root      = the sample nearest to the given centre (ties: the lower id)
//!   parent(i) = argmin_j ‖z_j − z_i‖  over the samples j with ‖z_j − z_root‖ < ‖z_i − z_root‖
//!               (ties: the lower id)
//!   depth(i)  = depth(parent(i)) + 1,  depth(root) = 0
//! ```
//!
//! Every parent is strictly closer to the root than its child, so the parents form a tree (no
//! cycles) whose levels can be solved in order: the samples of one level only need the results
//! of shallower levels, and are independent of each other. A sample at the same distance from
//! the root as an earlier one but not closer gets the nearest strictly closer sample as its
//! parent; the root's only candidate parent set is empty.

/// The warm-start tree of a design ([module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct WarmTree {
    /// The root sample (index into the design).
    pub root: usize,
    /// The parent of each sample (`None` for the root), as an index into the design.
    pub parent: Vec<Option<usize>>,
    /// The depth of each sample (0 for the root).
    pub depth: Vec<usize>,
}

impl WarmTree {
    /// The tree of the normalised points `z` rooted at the point nearest to `centre`; an empty
    /// design gives an empty tree (root 0).
    pub fn new(z: &[[f64; 3]], centre: [f64; 3]) -> Self {
        let n = z.len();
        let d2 = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
        let root = (0..n)
            .min_by(|&a, &b| d2(&z[a], &centre).total_cmp(&d2(&z[b], &centre)))
            .unwrap_or(0);
        let to_root: Vec<f64> = z
            .iter()
            .map(|p| d2(p, &z[root.min(n.max(1) - 1)]))
            .collect();
        let mut parent = vec![None; n];
        for i in 0..n {
            if i == root {
                continue;
            }
            parent[i] = (0..n)
                .filter(|&j| j != i && to_root[j] < to_root[i])
                .min_by(|&a, &b| d2(&z[a], &z[i]).total_cmp(&d2(&z[b], &z[i])));
            if parent[i].is_none() {
                // a sample as close to the root as the root itself (a duplicate): its child
                parent[i] = Some(root);
            }
        }
        // depths in the order of the distance to the root (parents come first)
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| to_root[a].total_cmp(&to_root[b]).then(a.cmp(&b)));
        let mut depth = vec![0; n];
        for &i in &order {
            if let Some(p) = parent[i] {
                depth[i] = depth[p] + 1;
            }
        }
        Self {
            root,
            parent,
            depth,
        }
    }

    /// The samples of each level, shallowest first, each level in index order.
    pub fn levels(&self) -> Vec<Vec<usize>> {
        let max = self.depth.iter().copied().max().unwrap_or(0);
        let mut out = vec![Vec::new(); if self.depth.is_empty() { 0 } else { max + 1 }];
        for (i, &d) in self.depth.iter().enumerate() {
            out[d].push(i);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parents are strictly closer to the root, the nearest such sample; depths follow; the
    /// levels partition the design.
    #[test]
    fn parents_are_the_nearest_samples_closer_to_the_root() {
        let z = [
            [0.9, 0.9, 0.9],
            [0.5, 0.5, 0.5],
            [0.6, 0.5, 0.5],
            [0.8, 0.5, 0.5],
            [0.1, 0.5, 0.5],
            [0.85, 0.85, 0.9],
        ];
        let t = WarmTree::new(&z, [0.5; 3]);
        assert_eq!(t.root, 1);
        assert_eq!(t.parent[1], None);
        assert_eq!(t.parent[2], Some(1));
        assert_eq!(t.parent[3], Some(2));
        assert_eq!(t.parent[4], Some(1));
        assert_eq!(t.parent[5], Some(3));
        assert_eq!(t.parent[0], Some(5));
        assert_eq!(t.depth, vec![4, 0, 1, 2, 1, 3]);
        let lv = t.levels();
        assert_eq!(lv, vec![vec![1], vec![2, 4], vec![3], vec![5], vec![0]]);
        let d2 = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
        for (i, p) in t.parent.iter().enumerate() {
            if let Some(p) = p {
                assert!(d2(&z[*p], &z[1]) < d2(&z[i], &z[1]));
            }
        }
    }

    /// Duplicates of the root hang from it; an empty design has no levels.
    #[test]
    fn duplicates_and_empty_designs() {
        let t = WarmTree::new(&[[0.5; 3], [0.5; 3]], [0.5; 3]);
        assert_eq!(t.root, 0);
        assert_eq!(t.parent, vec![None, Some(0)]);
        assert_eq!(t.levels(), vec![vec![0], vec![1]]);
        let e = WarmTree::new(&[], [0.5; 3]);
        assert!(e.levels().is_empty());
    }
}
