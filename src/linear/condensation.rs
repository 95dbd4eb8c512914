//! Static solves `K q = f` with the chains condensed out (docs/physics.md section 3,
//! "Static condensation of the chains").
//!
//! In the linear model's layout ([`super::Dofs`]) each mount's interior chain nodes couple
//! only to their neighbours and, at the chain's two ends, to the bodies: the chain block
//! `K_cc` of the stiffness is tridiagonal, and the chains do not couple to each other. So
//! `K q = f`, split into body DOFs `b` and chain nodes `c`, is solved by static condensation:
//! `X = K_cc^-1 K_cb` and `y = K_cc^-1 f_c` per chain by the tridiagonal (Thomas) sweep,
//! then the body DOFs from the condensed `(K_bb - K_bc X) q_b = f_b - K_bc y` (a 6x6 or
//! 12x12 LU), then `q_c = y - X q_b`. That is `O(n)` instead of the `O(n^3)` of a dense LU
//! over all `n` coordinates, and exact: the same equations, eliminated in another order.
//! The sweep needs no pivoting since `K_cc`, a chain of positive springs with both ends
//! held, is symmetric positive definite.

use nalgebra::{DMatrix, DVector};

use super::Dofs;

/// A tridiagonal system's coefficients: `lower[i] = K[i + 1][i]`, `diagonal[i] = K[i][i]`,
/// `upper[i] = K[i][i + 1]`.
struct Tridiagonal {
    lower: Vec<f64>,
    diagonal: Vec<f64>,
    upper: Vec<f64>,
}

impl Tridiagonal {
    /// Solves `T x = r` for each column of `rhs` in place: the Thomas sweep, forward
    /// `c'_i = u_i / (d_i - l_(i-1) c'_(i-1))`, `r'_i = (r_i - l_(i-1) r'_(i-1)) / (d_i -
    /// l_(i-1) c'_(i-1))`, then back `x_i = r'_i - c'_i x_(i+1)`. `None` if a pivot is zero
    /// or not finite.
    fn solve_in_place(&self, rhs: &mut DMatrix<f64>) -> Option<()> {
        let n = self.diagonal.len();
        let mut reduced_upper = vec![0.0; n];
        let mut pivot = self.diagonal[0];
        for i in 0..n {
            if i > 0 {
                pivot = self.diagonal[i] - self.lower[i - 1] * reduced_upper[i - 1];
            }
            if pivot == 0.0 || !pivot.is_finite() {
                return None;
            }
            if i + 1 < n {
                reduced_upper[i] = self.upper[i] / pivot;
            }
            for mut column in rhs.column_iter_mut() {
                let previous = if i > 0 { column[i - 1] } else { 0.0 };
                let lower = if i > 0 { self.lower[i - 1] } else { 0.0 };
                column[i] = (column[i] - lower * previous) / pivot;
            }
        }
        for mut column in rhs.column_iter_mut() {
            for i in (0..n - 1).rev() {
                column[i] -= reduced_upper[i] * column[i + 1];
            }
        }
        Some(())
    }
}

/// Whether `k` has the layout the condensation relies on: within the chain nodes, nonzero
/// entries only on the three diagonals of each chain's own block.
fn has_chain_layout(k: &DMatrix<f64>, dofs: &Dofs) -> bool {
    let nb = dofs.bodies();
    let chain_of = |i: usize| {
        dofs.chain_start
            .iter()
            .zip(&dofs.chain_len)
            .position(|(&s, &len)| i >= s && i < s + len)
    };
    let owner: Vec<Option<usize>> = (nb..dofs.total).map(chain_of).collect();
    (nb..dofs.total).all(|j| {
        (nb..dofs.total).all(|i| {
            let coupled =
                owner[i - nb].is_some() && owner[i - nb] == owner[j - nb] && i.abs_diff(j) <= 1;
            coupled || k[(i, j)] == 0.0
        })
    })
}

/// Solves `k q = f` for a matrix of the linear model's layout by condensing the chains
/// (module docs), or by a dense LU if `k` lacks that layout or a chain block will not
/// factor. `None` if `k` is singular.
pub(crate) fn solve(k: &DMatrix<f64>, f: &DVector<f64>, dofs: &Dofs) -> Option<DVector<f64>> {
    if let Some(q) = solve_condensed(k, f, dofs) {
        return Some(q);
    }
    k.clone().lu().solve(f)
}

fn solve_condensed(k: &DMatrix<f64>, f: &DVector<f64>, dofs: &Dofs) -> Option<DVector<f64>> {
    if !has_chain_layout(k, dofs) {
        return None;
    }
    let nb = dofs.bodies();
    let mut condensed = k.view((0, 0), (nb, nb)).into_owned();
    let mut load = f.rows(0, nb).into_owned();
    // Per chain: its start, length and `[y | X]`.
    let mut chains = Vec::new();
    for (&s, &len) in dofs.chain_start.iter().zip(&dofs.chain_len) {
        if len == 0 {
            continue;
        }
        let t = Tridiagonal {
            lower: (0..len - 1).map(|i| k[(s + i + 1, s + i)]).collect(),
            diagonal: (0..len).map(|i| k[(s + i, s + i)]).collect(),
            upper: (0..len - 1).map(|i| k[(s + i, s + i + 1)]).collect(),
        };
        let mut solved = DMatrix::<f64>::zeros(len, 1 + nb);
        solved.column_mut(0).copy_from(&f.rows(s, len));
        solved
            .columns_mut(1, nb)
            .copy_from(&k.view((s, 0), (len, nb)));
        t.solve_in_place(&mut solved)?;
        let coupling = k.view((0, s), (nb, len));
        load -= coupling * solved.column(0);
        condensed -= coupling * solved.columns(1, nb);
        chains.push((s, len, solved));
    }
    let bodies = condensed.lu().solve(&load)?;
    let mut q = DVector::<f64>::zeros(dofs.total);
    q.rows_mut(0, nb).copy_from(&bodies);
    for (s, len, solved) in chains {
        let nodes = solved.column(0) - solved.columns(1, nb) * &bodies;
        q.rows_mut(s, len).copy_from(&nodes);
    }
    Some(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body DOF on a chain of three springs to ground (two interior nodes) and a spring of
    /// its own: the condensed solve equals the dense LU.
    #[test]
    fn the_condensed_solve_equals_the_dense_one() {
        let dofs = Dofs {
            receiver_body: false,
            chain_start: vec![6],
            chain_len: vec![2],
            total: 8,
        };
        let mut k = DMatrix::<f64>::identity(8, 8) * 1e4;
        let (k0, k1, k2) = (3e5, 7e5, 2e5);
        // Body DOF 2 to node 6 (k0), node 6 to node 7 (k1), node 7 to ground (k2).
        k[(2, 2)] += k0;
        k[(6, 6)] = k0 + k1;
        k[(7, 7)] = k1 + k2;
        k[(2, 6)] = -k0;
        k[(6, 2)] = -k0;
        k[(6, 7)] = -k1;
        k[(7, 6)] = -k1;
        k[(0, 3)] = 2e3;
        k[(3, 0)] = 2e3;
        let f = DVector::from_fn(8, |i, _| 1.0 + i as f64);
        let dense = k.clone().lu().solve(&f).expect("regular");
        let condensed = solve_condensed(&k, &f, &dofs).expect("the chain layout");
        assert!((&dense - &condensed).amax() <= 1e-14 * dense.amax());
    }

    #[test]
    fn a_coupling_between_chain_nodes_two_apart_is_not_the_layout() {
        let dofs = Dofs {
            receiver_body: false,
            chain_start: vec![6],
            chain_len: vec![3],
            total: 9,
        };
        let mut k = DMatrix::<f64>::identity(9, 9);
        k[(6, 8)] = 0.5;
        k[(8, 6)] = 0.5;
        assert!(!has_chain_layout(&k, &dofs));
    }
}
