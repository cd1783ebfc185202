/// βL of the first free–free mode of a uniform beam: the first non-zero root of cosh·cos = 1
/// (4.73004 to the six figures, here to full precision so that ∫φ² = L holds to rounding).
pub const FIRST_FREE_FREE_ROOT: f64 = 4.730_040_744_862_704;

/// The car body's first vertical bending mode: that of a free–free uniform beam of length L.
///
/// φ(ξ) = cosh βξ + cos βξ − σ (sinh βξ + sin βξ), ξ = x + L/2 ∈ [0, L], βL the first root of
/// cosh βL · cos βL = 1 and σ = (cosh βL − cos βL)/(sinh βL − sin βL). With this σ, ∫₀ᴸ φ² dξ = L
/// exactly, so the modal mass ∫ρAφ² is the car-body mass and the modal coordinate q is in metres of
/// end deflection / φ(±L/2) = 2. φ is symmetric about the centre and, unlike a rigid body's motion,
/// has no net momentum (∫φ = 0) nor angular momentum (∫ξφ about the centre = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BendingMode {
    length: f64,
    beta: f64,
    sigma: f64,
}

impl BendingMode {
    /// The mode of a beam `length` metres long (positive, checked by the vehicle's validation).
    pub fn new(length: f64) -> Self {
        let bl = FIRST_FREE_FREE_ROOT;
        Self {
            length,
            beta: bl / length,
            sigma: (bl.cosh() - bl.cos()) / (bl.sinh() - bl.sin()),
        }
    }

    /// Beam length L, m.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// φ at ξ (m from the rear end, 0 ≤ ξ ≤ L), dimensionless.
    pub fn shape_from_end(&self, xi: f64) -> f64 {
        let b = self.beta * xi;
        b.cosh() + b.cos() - self.sigma * (b.sinh() + b.sin())
    }

    /// φ at x (m forward of the car-body centre), dimensionless.
    pub fn shape(&self, x: f64) -> f64 {
        self.shape_from_end(x + 0.5 * self.length)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Composite Simpson over [0, L] with `n` (even) intervals.
    fn integrate(mode: &BendingMode, f: impl Fn(f64, f64) -> f64, n: usize) -> f64 {
        let l = mode.length();
        let h = l / n as f64;
        let total: f64 = (0..=n)
            .map(|i| {
                let xi = i as f64 * h;
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * f(xi, mode.shape_from_end(xi))
            })
            .sum();
        total * h / 3.0
    }

    #[test]
    fn the_root_solves_the_frequency_equation() {
        let bl = FIRST_FREE_FREE_ROOT;
        assert!((bl.cosh() * bl.cos() - 1.0).abs() < 1e-12);
        assert!((bl - 4.73004).abs() < 1e-5);
    }

    #[test]
    fn the_shape_is_normalised_to_the_length() {
        for l in [25.0, 19.0, 1.0] {
            let mode = BendingMode::new(l);
            let norm = integrate(&mode, |_, phi| phi * phi, 2000);
            assert!((norm / l - 1.0).abs() < 1e-10, "L = {l}: ∫φ² = {norm}");
        }
    }

    #[test]
    fn the_shape_is_symmetric_and_free_of_rigid_motion() {
        let mode = BendingMode::new(25.0);
        for k in 0..=50 {
            let xi = 25.0 * k as f64 / 50.0;
            let (a, b) = (mode.shape_from_end(xi), mode.shape_from_end(25.0 - xi));
            assert!((a - b).abs() < 1e-9, "ξ = {xi}: {a} vs {b}");
        }
        assert!(integrate(&mode, |_, phi| phi, 2000).abs() < 1e-9);
        assert!(integrate(&mode, |xi, phi| (xi - 12.5) * phi, 2000).abs() < 1e-9);
        // Free ends deflect by 2, and the centre the other way.
        assert!((mode.shape(12.5) - 2.0).abs() < 1e-9);
        assert!(mode.shape(0.0) < 0.0);
    }
}
