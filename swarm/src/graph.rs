//! The communication (or sensing) graph of a swarm in compressed rows.

/// An undirected graph over slots `0..n` in compressed rows: each edge is stored in both
/// of its rows, every row is sorted, and there are no self loops and no duplicates.
///
/// The fields are private because the metrics rely on those invariants; build one with
/// [`Graph::from_edges`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Graph {
    /// `offsets[i]..offsets[i + 1]` is row `i` of `neighbours`; `n + 1` entries.
    offsets: Vec<usize>,
    /// The rows one after another.
    neighbours: Vec<u32>,
}

/// How a graph falls apart into connected components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Components {
    /// Number of connected components (isolated nodes count as one each).
    pub(crate) count: usize,
    /// Nodes in the largest component; 0 for the empty graph.
    pub(crate) largest: usize,
}

impl Graph {
    /// Builds the graph over slots `0..n` from a list of undirected edges, in any order
    /// and either orientation.
    ///
    /// Self loops, repeated edges (in either orientation) and edges naming a slot `>= n`
    /// are ignored. Cost: O(E log E) for E edges.
    pub fn from_edges(n: usize, edges: &[(u32, u32)]) -> Graph {
        let mut both: Vec<(u32, u32)> = Vec::with_capacity(2 * edges.len());
        for &(a, b) in edges {
            if a != b && (a as usize) < n && (b as usize) < n {
                both.push((a, b));
                both.push((b, a));
            }
        }
        // Sorting the (row, neighbour) pairs gives sorted rows and puts duplicates side by
        // side; the order is total, so the result does not depend on the input order.
        both.sort_unstable();
        both.dedup();
        let mut offsets = vec![0_usize; n + 1];
        for &(a, _) in &both {
            offsets[a as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let neighbours = both.into_iter().map(|(_, b)| b).collect();
        Graph {
            offsets,
            neighbours,
        }
    }

    /// Number of slots `n` (nodes, with or without edges).
    pub fn node_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.neighbours.len() / 2
    }

    /// The neighbours of slot `i`, sorted ascending; empty for a slot `>= n`.
    pub fn neighbours(&self, i: usize) -> &[u32] {
        match (self.offsets.get(i), self.offsets.get(i + 1)) {
            (Some(&start), Some(&end)) => self.neighbours.get(start..end).unwrap_or(&[]),
            _ => &[],
        }
    }

    /// The largest degree; 0 for a graph without edges.
    pub(crate) fn max_degree(&self) -> usize {
        self.offsets
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0)
    }

    /// The subgraph induced by the slots `i < n` with `keep[i]`, relabelled `0..k` in
    /// ascending order of the old slot. Slots past `keep.len()` are dropped.
    pub(crate) fn induced(&self, keep: &[bool]) -> Graph {
        let n = self.node_count();
        // New label of each kept slot; u32::MAX marks a dropped one.
        let mut label = vec![u32::MAX; n];
        let mut next = 0_u32;
        for (i, slot) in label.iter_mut().enumerate() {
            if keep.get(i) == Some(&true) {
                *slot = next;
                next += 1;
            }
        }
        let mut offsets = Vec::with_capacity(next as usize + 1);
        offsets.push(0);
        let mut neighbours = Vec::new();
        for i in 0..n {
            if label[i] == u32::MAX {
                continue;
            }
            // Relabelling is monotone, so the rows stay sorted without a new sort.
            neighbours.extend(
                self.neighbours(i)
                    .iter()
                    .map(|&j| label[j as usize])
                    .filter(|&l| l != u32::MAX),
            );
            offsets.push(neighbours.len());
        }
        Graph {
            offsets,
            neighbours,
        }
    }

    /// The same graph with `extra` isolated slots appended.
    pub(crate) fn with_isolated(mut self, extra: usize) -> Graph {
        let end = self.neighbours.len();
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.offsets.extend(std::iter::repeat_n(end, extra));
        self
    }

    /// Connected components by breadth-first search from each unvisited slot in
    /// ascending order. Cost: O(n + E).
    pub(crate) fn components(&self) -> Components {
        let n = self.node_count();
        let mut seen = vec![false; n];
        let mut queue: Vec<u32> = Vec::with_capacity(n);
        let mut count = 0;
        let mut largest = 0;
        for start in 0..n {
            if seen[start] {
                continue;
            }
            count += 1;
            seen[start] = true;
            queue.clear();
            queue.push(start as u32);
            let mut head = 0;
            while let Some(&i) = queue.get(head) {
                head += 1;
                for &j in self.neighbours(i as usize) {
                    if !seen[j as usize] {
                        seen[j as usize] = true;
                        queue.push(j);
                    }
                }
            }
            largest = largest.max(queue.len());
        }
        Components { count, largest }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_sorted_symmetric_and_clean() {
        let g = Graph::from_edges(5, &[(3, 1), (1, 3), (0, 0), (1, 0), (4, 9), (2, 1), (0, 1)]);
        assert_eq!(g.node_count(), 5);
        assert_eq!(g.edge_count(), 3);
        assert_eq!(g.neighbours(0), &[1]);
        assert_eq!(g.neighbours(1), &[0, 2, 3]);
        assert_eq!(g.neighbours(2), &[1]);
        assert_eq!(g.neighbours(3), &[1]);
        assert!(g.neighbours(4).is_empty());
        assert!(g.neighbours(5).is_empty());
        assert_eq!(g.max_degree(), 3);
    }

    #[test]
    fn empty_graphs() {
        let g = Graph::from_edges(0, &[(0, 1)]);
        assert_eq!(g.node_count(), 0);
        assert_eq!(g.edge_count(), 0);
        assert!(g.neighbours(0).is_empty());
        assert_eq!(
            g.components(),
            Components {
                count: 0,
                largest: 0
            }
        );
        assert_eq!(Graph::default().node_count(), 0);
    }

    #[test]
    fn induced_relabels_in_order() {
        // Path 0-1-2-3-4; keep 0, 2, 3, 4 -> isolated 0 and path 1-2-3.
        let g = Graph::from_edges(5, &[(0, 1), (1, 2), (2, 3), (3, 4)]);
        let s = g.induced(&[true, false, true, true, true]);
        assert_eq!(s.node_count(), 4);
        assert!(s.neighbours(0).is_empty());
        assert_eq!(s.neighbours(1), &[2]);
        assert_eq!(s.neighbours(2), &[1, 3]);
        assert_eq!(s.neighbours(3), &[2]);
        assert_eq!(
            s.components(),
            Components {
                count: 2,
                largest: 3
            }
        );
    }
}
