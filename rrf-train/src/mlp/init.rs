//! Initial weights.

use rand::{Rng, RngExt};

use super::Network;

/// How initial weights are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Initialisation {
    /// Every weight and bias uniform in `[−1, 1]` (DESIGN §1).
    #[default]
    Uniform,
    /// Nguyen & Widrow (1990), "Improving the learning speed of 2-layer
    /// neural networks by choosing initial values of the adaptive weights",
    /// IJCNN, doi:10.1109/IJCNN.1990.137819 (MATLAB `initnw`): each tanh
    /// layer's weight rows are uniform directions scaled to norm
    /// `β = 0.7·H^{1/n_in}` (H units, `n_in` inputs) and its biases uniform
    /// in `[−β, β]`, so that the units' active regions tile the input box;
    /// the linear output layer is uniform in `[−1, 1]`.
    NguyenWidrow,
}

impl Initialisation {
    /// Draws the parameters of `net` from `rng`.
    pub fn draw<R: Rng + ?Sized>(self, net: &Network, rng: &mut R) -> Vec<f64> {
        let mut p: Vec<f64> = (0..net.parameter_count()).map(|_| rng.random_range(-1.0..=1.0)).collect();
        if self == Initialisation::NguyenWidrow {
            for l in 0..net.layers() - 1 {
                let (n_in, n_out, off) = net.layer(l);
                if n_in == 0 {
                    continue;
                }
                let beta = 0.7 * (n_out as f64).powf(1.0 / n_in as f64);
                for j in 0..n_out {
                    let row = &mut p[off + j * n_in..off + (j + 1) * n_in];
                    let norm = row.iter().map(|w| w * w).sum::<f64>().sqrt();
                    if norm > 0.0 {
                        row.iter_mut().for_each(|w| *w *= beta / norm);
                    }
                }
                for b in &mut p[off + n_in * n_out..off + (n_in + 1) * n_out] {
                    *b *= beta;
                }
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::StdRng;

    #[test]
    fn draws_are_in_range_and_reproducible() {
        let net = Network::new(15, &[20, 10], 3).unwrap();
        let a = Initialisation::Uniform.draw(&net, &mut StdRng::seed_from_u64(7));
        let b = Initialisation::Uniform.draw(&net, &mut StdRng::seed_from_u64(7));
        assert_eq!(a, b);
        assert!(a.iter().all(|w| (-1.0..=1.0).contains(w)));
        let nw = Initialisation::NguyenWidrow.draw(&net, &mut StdRng::seed_from_u64(7));
        let (n_in, _, off) = net.layer(0);
        let norm = nw[off..off + n_in].iter().map(|w| w * w).sum::<f64>().sqrt();
        assert!((norm - 0.7 * 20f64.powf(1.0 / 15.0)).abs() < 1e-12);
    }
}
