//! Compressed-column matrices from triplets, in linear time.
//!
//! Why: Clarabel's `CscMatrix::new_from_triplets` sorts the triplets by comparison
//! through an index permutation, and the Newton step's KKT matrices carry up to 1e6 of
//! them (the augmentation's `ρ AᵀA` over the active rows): their assembly took 26-30 ms
//! against 2 ms per factorisation on `step` (session 44's `kkt:` trace). Two stable
//! bucket passes, by row and then by column, give the same order in O(entries): 7-8 ms
//! there, and the same path bit for bit.

use clarabel::algebra::CscMatrix;

/// The `m × n` matrix with entries `v[k]` at `(i[k], j[k])`, repeated positions summed
/// in the order given and explicit zeros kept: exactly what
/// `CscMatrix::new_from_triplets` builds from the same triplets.
pub fn from_triplets(m: usize, n: usize, i: &[usize], j: &[usize], v: &[f64]) -> CscMatrix<f64> {
    assert!(
        i.len() == j.len() && j.len() == v.len(),
        "triplets of one length"
    );
    let by_row = bucket(m, i, 0..i.len());
    let sorted = bucket(n, j, by_row.into_iter());
    let mut colptr = vec![0; n + 1];
    let mut rowval: Vec<usize> = Vec::with_capacity(v.len());
    let mut nzval: Vec<f64> = Vec::with_capacity(v.len());
    let mut at = 0;
    for c in 0..n {
        let start = rowval.len();
        while at < sorted.len() && j[sorted[at]] == c {
            let k = sorted[at];
            match (rowval.last(), nzval.last_mut()) {
                (Some(&r), Some(x)) if rowval.len() > start && r == i[k] => *x += v[k],
                _ => {
                    rowval.push(i[k]);
                    nzval.push(v[k]);
                }
            }
            at += 1;
        }
        colptr[c + 1] = rowval.len();
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The entries `order` yields, stably sorted by `key[k] < buckets`.
fn bucket(buckets: usize, key: &[usize], order: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut next = vec![0; buckets + 1];
    for &b in key {
        next[b + 1] += 1;
    }
    for b in 0..buckets {
        next[b + 1] += next[b];
    }
    let mut out = vec![0; key.len()];
    for k in order {
        out[next[key[k]]] = k;
        next[key[k]] += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_matrix_is_clarabels_bit_for_bit() {
        // Repeated positions (summed in input order, which decides the last bit), an
        // explicit zero, empty rows and columns, entries given in no order.
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            seed >> 33
        };
        let (m, n) = (7, 9);
        let (mut i, mut j, mut v) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..200 {
            i.push((next() % 5) as usize);
            j.push((next() % 8) as usize);
            v.push((next() % 1000) as f64 / 7.0 - 60.0);
        }
        i.push(6);
        j.push(0);
        v.push(0.0);
        let ours = from_triplets(m, n, &i, &j, &v);
        let theirs = CscMatrix::new_from_triplets(m, n, i, j, v);
        assert_eq!(ours.colptr, theirs.colptr);
        assert_eq!(ours.rowval, theirs.rowval);
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&ours.nzval), bits(&theirs.nzval));
        assert_eq!((ours.m, ours.n), (m, n));
    }

    #[test]
    fn no_triplets_give_an_empty_matrix() {
        let a = from_triplets(3, 2, &[], &[], &[]);
        assert_eq!(a.colptr, vec![0, 0, 0]);
        assert!(a.rowval.is_empty() && a.nzval.is_empty());
    }
}
