//! Gauss–Legendre quadrature on [a, b], used by the tooth-energy integrals and the Fourier fit.

/// Nodes and weights of the n-point Gauss–Legendre rule on [−1, 1].
///
/// The nodes are the roots of the Legendre polynomial P_n, found by Newton's method from the
/// Chebyshev-like first guess cos(π(i − 1/4)/(n + 1/2)); the weights are
/// w_i = 2/((1 − x_i²)·P_n'(x_i)²) (Abramowitz & Stegun 25.4.29).
#[derive(Debug, Clone, PartialEq)]
pub struct GaussLegendre {
    nodes: Vec<f64>,
    weights: Vec<f64>,
}

impl GaussLegendre {
    /// The n-point rule (n ≥ 1).
    pub fn new(n: usize) -> Self {
        assert!(n >= 1, "Gauss-Legendre rule needs at least one node");
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        let nf = n as f64;
        for i in 0..n.div_ceil(2) {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut dp = 0.0;
            for _ in 0..100 {
                // Three-term recurrence for P_n(x) and its derivative.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                let pn = if n == 1 { x } else { p1 };
                let pm1 = if n == 1 { 1.0 } else { p0 };
                dp = nf * (x * pn - pm1) / (x * x - 1.0);
                let dx = pn / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        if n % 2 == 1 {
            nodes[n / 2] = 0.0;
        }
        Self { nodes, weights }
    }

    /// ∫_a^b f, split into `panels` equal panels with this rule on each.
    pub fn integrate(&self, a: f64, b: f64, panels: usize, mut f: impl FnMut(f64) -> f64) -> f64 {
        let panels = panels.max(1);
        let h = (b - a) / panels as f64;
        let mut sum = 0.0;
        for p in 0..panels {
            let mid = a + (p as f64 + 0.5) * h;
            let half = 0.5 * h;
            for (x, w) in self.nodes.iter().zip(&self.weights) {
                sum += w * half * f(mid + half * x);
            }
        }
        sum
    }

    /// [`Self::integrate`] of two integrands that share their work (`f` returns both values at
    /// one node): each sum is accumulated in the same order, so each is bit for bit the
    /// single-integrand result.
    pub fn integrate2(
        &self,
        a: f64,
        b: f64,
        panels: usize,
        mut f: impl FnMut(f64) -> [f64; 2],
    ) -> [f64; 2] {
        let panels = panels.max(1);
        let h = (b - a) / panels as f64;
        let mut sum = [0.0; 2];
        for p in 0..panels {
            let mid = a + (p as f64 + 0.5) * h;
            let half = 0.5 * h;
            for (x, w) in self.nodes.iter().zip(&self.weights) {
                let [f0, f1] = f(mid + half * x);
                sum[0] += w * half * f0;
                sum[1] += w * half * f1;
            }
        }
        sum
    }

    /// The nodes x and weight factors w·h/2 of [`Self::integrate`] on [a, b] with `panels`
    /// panels, in its summation order: Σ factor·f(x) over them is its result bit for bit.
    pub fn points(&self, a: f64, b: f64, panels: usize) -> impl Iterator<Item = (f64, f64)> + '_ {
        let panels = panels.max(1);
        let h = (b - a) / panels as f64;
        (0..panels).flat_map(move |p| {
            let mid = a + (p as f64 + 0.5) * h;
            let half = 0.5 * h;
            self.nodes
                .iter()
                .zip(&self.weights)
                .map(move |(x, w)| (mid + half * x, w * half))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_for_polynomials_up_to_degree_2n_minus_1() {
        for n in 1..=12 {
            let g = GaussLegendre::new(n);
            let deg = 2 * n - 1;
            // ∫_0^2 x^deg dx = 2^(deg+1)/(deg+1)
            let exact = 2f64.powi(deg as i32 + 1) / (deg as f64 + 1.0);
            let got = g.integrate(0.0, 2.0, 1, |x| x.powi(deg as i32));
            assert!(
                (got - exact).abs() < 1e-12 * exact,
                "n={n}: {got} vs {exact}"
            );
            let wsum: f64 = g.weights.iter().sum();
            assert!((wsum - 2.0).abs() < 1e-13);
        }
        let g = GaussLegendre::new(8);
        let got = g.integrate(0.0, std::f64::consts::PI, 4, f64::sin);
        assert!((got - 2.0).abs() < 1e-13);
    }

    #[test]
    fn the_shared_and_tabulated_forms_are_the_single_integral_bit_for_bit() {
        let g = GaussLegendre::new(16);
        let (f, h) = (|x: f64| x.sin() / (1.5 + x), |x: f64| (0.3 * x).exp());
        for (a, b, panels) in [(0.0, 1.0, 1), (-0.7, 2.3, 4), (0.2, -1.1, 8)] {
            let want = [g.integrate(a, b, panels, f), g.integrate(a, b, panels, h)];
            assert_eq!(g.integrate2(a, b, panels, |x| [f(x), h(x)]), want);
            let tabulated = g.points(a, b, panels).fold(0.0, |s, (x, w)| s + w * f(x));
            assert_eq!(tabulated.to_bits(), want[0].to_bits());
            assert_eq!(g.points(a, b, panels).count(), 16 * panels);
        }
    }
}
