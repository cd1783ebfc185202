use nalgebra::{Complex, DMatrix, DVector};

use super::TwoBogieModel;

/// One vibration mode of the two-bogie coach: a complex pole pair of A.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoBogieMode {
    /// What moves: the dominant degree of freedom's family (see [`TwoBogieModes::of`]), e.g.
    /// `car_body_bounce`, `bogie_front_pitch`, `bogie_bounce_in_phase`, `wheelsets`.
    pub name: &'static str,
    /// The pole λ with Im λ > 0, 1/s.
    pub eigenvalue: Complex<f64>,
    /// Undamped natural frequency |λ|/2π, Hz.
    pub natural_frequency_hz: f64,
    /// Damped frequency Im(λ)/2π, Hz.
    pub damped_frequency_hz: f64,
    /// Damping ratio −Re(λ)/|λ|.
    pub damping_ratio: f64,
    /// Share of the mode's kinetic energy in each degree of freedom, m_i·|v_i|² / Σ, in the model's
    /// DOF order (sums to 1).
    pub energy_shares: Vec<f64>,
    /// The complex mode shape (displacements), scaled so that its largest component is 1.
    pub shape: Vec<Complex<f64>>,
}

/// Every oscillating mode of a model, sorted by natural frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoBogieModes {
    pub modes: Vec<TwoBogieMode>,
    /// Real poles (overdamped motions), 1/s; empty for the presets.
    pub real_poles: Vec<f64>,
}

/// Families of degrees of freedom a mode is named after.
const FAMILIES: [(&str, &[&str]); 6] = [
    ("car_body_bounce", &["car_body_bounce"]),
    ("car_body_pitch", &["car_body_pitch"]),
    ("car_body_bending", &["car_body_bending"]),
    ("bogie_bounce", &["bogie_front_bounce", "bogie_rear_bounce"]),
    ("bogie_pitch", &["bogie_front_pitch", "bogie_rear_pitch"]),
    (
        "wheelsets",
        &["wheelset_1", "wheelset_2", "wheelset_3", "wheelset_4"],
    ),
];

impl TwoBogieModes {
    /// Poles from the eigenvalues of A; each pole's mode shape from inverse iteration on A − λI (the
    /// damped shape, since nalgebra gives eigenvectors only for symmetric matrices).
    ///
    /// A mode is named after the family of degrees of freedom holding most of its kinetic energy.
    /// A bogie mode is named after one bogie (`bogie_front_bounce`) when that bogie holds at least
    /// 90 % of the family's energy; on a symmetric vehicle the two bogies move together, so the
    /// mode is `bogie_bounce_in_phase` or `bogie_bounce_anti_phase` (pitch likewise). The four
    /// wheelset modes, 0.1 % apart on their contact springs, are all `wheelsets`.
    pub fn of(model: &TwoBogieModel) -> Self {
        let mut modes = Vec::new();
        let mut real_poles = Vec::new();
        let mut poles = Vec::new();
        for lambda in model.a.complex_eigenvalues().iter() {
            if lambda.im == 0.0 {
                real_poles.push(lambda.re);
            } else if lambda.im > 0.0 {
                poles.push(*lambda);
            }
        }
        poles.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        let mut first = 0;
        while first < poles.len() {
            // Poles equal to rounding (the two bogies' pitch, which the car body does not couple)
            // share an eigenspace: one shape per pole, independent, each as local as it can be.
            let mut last = first + 1;
            while last < poles.len()
                && (poles[last] - poles[first]).norm() <= 1e-7 * poles[first].norm()
            {
                last += 1;
            }
            let shapes = cluster_shapes(model, poles[first], last - first);
            for (lambda, v) in poles[first..last].iter().zip(shapes) {
                modes.push(mode(model, *lambda, &v));
            }
            first = last;
        }
        modes.sort_by(|a, b| a.natural_frequency_hz.total_cmp(&b.natural_frequency_hz));
        real_poles.sort_by(f64::total_cmp);
        Self { modes, real_poles }
    }

    /// The lowest-frequency mode called `name`.
    pub fn mode(&self, name: &str) -> Option<&TwoBogieMode> {
        self.modes.iter().find(|m| m.name == name)
    }
}

fn mode(model: &TwoBogieModel, lambda: Complex<f64>, v: &DVector<Complex<f64>>) -> TwoBogieMode {
    let n = model.dof_count();
    let energy: Vec<f64> = (0..n)
        .map(|i| model.mass[(i, i)] * v[i].norm_sqr())
        .collect();
    let total: f64 = energy.iter().sum();
    let energy_shares: Vec<f64> = energy.iter().map(|e| e / total).collect();
    let top = (0..n)
        .map(|i| v[i])
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or(Complex::new(1.0, 0.0));
    let shape: Vec<Complex<f64>> = (0..n).map(|i| v[i] / top).collect();
    let omega = lambda.norm();
    TwoBogieMode {
        name: name_of(model, &energy_shares, &shape),
        eigenvalue: lambda,
        natural_frequency_hz: omega / (2.0 * std::f64::consts::PI),
        damped_frequency_hz: lambda.im / (2.0 * std::f64::consts::PI),
        damping_ratio: -lambda.re / omega,
        energy_shares,
        shape,
    }
}

/// `count` independent eigenvectors for a pole of that multiplicity (1 for a simple pole).
///
/// Inverse iteration from a generic start gives a simple pole's vector. For a repeated pole it
/// would give one arbitrary mixture, so every unit start (one per displacement) is iterated and the
/// most localised results that are independent of those already taken are kept.
fn cluster_shapes(
    model: &TwoBogieModel,
    lambda: Complex<f64>,
    count: usize,
) -> Vec<DVector<Complex<f64>>> {
    let states = model.state_count();
    if count == 1 {
        let start = DVector::from_fn(states, |i, _| {
            Complex::new(1.0 + 0.1 * i as f64, 0.05 * i as f64)
        });
        return vec![eigenvector(&model.a, lambda, start)];
    }
    let n = model.dof_count();
    let mut candidates: Vec<(f64, DVector<Complex<f64>>)> = (0..n)
        .map(|i| {
            let mut start = DVector::zeros(states);
            start[i] = Complex::new(1.0, 0.0);
            let v = eigenvector(&model.a, lambda, start);
            let energy: Vec<f64> = (0..n)
                .map(|k| model.mass[(k, k)] * v[k].norm_sqr())
                .collect();
            let total: f64 = energy.iter().sum();
            let largest = energy.iter().copied().fold(0.0, f64::max);
            (largest / total, v)
        })
        .collect();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut chosen: Vec<DVector<Complex<f64>>> = Vec::new();
    let mut basis: Vec<DVector<Complex<f64>>> = Vec::new();
    for (_, v) in candidates {
        if chosen.len() == count {
            break;
        }
        let mut residual = v.clone();
        for b in &basis {
            let projection = b.dotc(&residual);
            residual -= b * projection;
        }
        let norm = residual.norm();
        if norm > 0.3 {
            basis.push(residual.unscale(norm));
            chosen.push(v);
        }
    }
    // A defective pole (never for a physical vehicle) leaves fewer vectors: repeat the last.
    while chosen.len() < count {
        let last = chosen
            .last()
            .cloned()
            .unwrap_or_else(|| DVector::zeros(states));
        chosen.push(last);
    }
    chosen
}

fn name_of(model: &TwoBogieModel, shares: &[f64], shape: &[Complex<f64>]) -> &'static str {
    let share_of = |dofs: &[&str]| -> f64 {
        dofs.iter()
            .filter_map(|d| model.dof_index(d))
            .map(|i| shares[i])
            .sum()
    };
    let (family, dofs) = FAMILIES
        .iter()
        .max_by(|a, b| share_of(a.1).total_cmp(&share_of(b.1)))
        .copied()
        .unwrap_or(FAMILIES[0]);
    if dofs.len() != 2 {
        return family;
    }
    let (front, rear) = (
        model.dof_index(dofs[0]).unwrap_or(0),
        model.dof_index(dofs[1]).unwrap_or(0),
    );
    let whole = shares[front] + shares[rear];
    let in_phase = (shape[front] * shape[rear].conj()).re > 0.0;
    match (
        family,
        shares[front] / whole,
        shares[rear] / whole,
        in_phase,
    ) {
        (_, f, _, _) if f >= 0.9 => dofs[0],
        (_, _, r, _) if r >= 0.9 => dofs[1],
        ("bogie_bounce", _, _, true) => "bogie_bounce_in_phase",
        ("bogie_bounce", _, _, false) => "bogie_bounce_anti_phase",
        (_, _, _, true) => "bogie_pitch_in_phase",
        _ => "bogie_pitch_anti_phase",
    }
}

/// Right eigenvector of `a` for `lambda` by three steps of inverse iteration from `start`; the
/// shift is moved off λ by a relative 1e-9 so that the factorisation stays regular.
fn eigenvector(
    a: &DMatrix<f64>,
    lambda: Complex<f64>,
    start: DVector<Complex<f64>>,
) -> DVector<Complex<f64>> {
    let n = a.nrows();
    let shift = lambda * Complex::new(1.0 + 1e-9, 1e-9);
    let mut shifted = a.map(|v| Complex::new(v, 0.0));
    for i in 0..n {
        shifted[(i, i)] -= shift;
    }
    let lu = shifted.lu();
    let mut v = start;
    for _ in 0..3 {
        match lu.solve(&v) {
            Some(next) => {
                let norm = next.norm();
                v = next.unscale(norm);
            }
            None => break,
        }
    }
    v
}
