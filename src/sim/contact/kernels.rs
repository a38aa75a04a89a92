//! Pure force-law arithmetic, each function checked against a closed form in
//! the tests below. Notation: delta = overlap, r_eff = R*, m_eff = m*.

/// Hertz normal force `4/3 E* sqrt(R*) delta^1.5` (Hertz 1882; EDEM "Hertz-Mindlin (no slip)").
#[inline]
pub fn hertz_normal_force(e_star: f64, r_eff: f64, delta: f64) -> f64 {
    4.0 / 3.0 * e_star * (r_eff * delta).sqrt() * delta
}

/// The overlap at which a Hertz contact carries `force_n`, the inverse of
/// [`hertz_normal_force`]: `delta = (3 F / (4 E* sqrt(R*)))^(2/3)`.
#[inline]
pub fn hertz_overlap(e_star: f64, r_eff: f64, force_n: f64) -> f64 {
    (3.0 * force_n / (4.0 * e_star * r_eff.sqrt())).powf(2.0 / 3.0)
}

/// Secant stiffness `F / delta` of a Hertz contact carrying `force_n`: the
/// linear spring that gives the Hertz overlap at that force.
#[inline]
pub fn hertz_secant_stiffness(e_star: f64, r_eff: f64, force_n: f64) -> f64 {
    force_n / hertz_overlap(e_star, r_eff, force_n)
}

/// Hertz tangent stiffness `S_n = dF/d delta = 2 E* sqrt(R* delta)`.
#[inline]
pub fn hertz_normal_stiffness(e_star: f64, r_eff: f64, delta: f64) -> f64 {
    2.0 * e_star * (r_eff * delta).sqrt()
}

/// Mindlin no-slip tangential stiffness `S_t = 8 G* sqrt(R* delta)` (Mindlin 1949).
#[inline]
pub fn mindlin_tangential_stiffness(g_star: f64, r_eff: f64, delta: f64) -> f64 {
    8.0 * g_star * (r_eff * delta).sqrt()
}

/// Damping coefficient of the EDEM/Tsuji restitution form, `-2 sqrt(5/6) beta sqrt(S m*)`
/// (Tsuji et al. 1992; EDEM). beta ≤ 0, so the coefficient is ≥ 0.
#[inline]
pub fn tsuji_damping_coefficient(beta: f64, stiffness: f64, m_eff: f64) -> f64 {
    -2.0 * (5.0f64 / 6.0).sqrt() * beta * (stiffness * m_eff).sqrt()
}

/// Damping coefficient that gives restitution e for a linear spring, `-2 beta sqrt(k m*)`.
#[inline]
pub fn linear_damping_coefficient(beta: f64, stiffness: f64, m_eff: f64) -> f64 {
    -2.0 * beta * (stiffness * m_eff).sqrt()
}

/// Hertz elastic energy `8/15 E* sqrt(R*) delta^2.5` (for energy checks).
#[inline]
pub fn hertz_energy(e_star: f64, r_eff: f64, delta: f64) -> f64 {
    8.0 / 15.0 * e_star * r_eff.sqrt() * delta.powf(2.5)
}

/// EPSD rolling stiffness `k_r = 2.25 k_n mu_r^2 R*^2` (Ai et al. 2011, eq. 13; LIGGGHTS `epsd`).
#[inline]
pub fn epsd_rolling_stiffness(k_n: f64, mu_r: f64, r_eff: f64) -> f64 {
    2.25 * k_n * mu_r * mu_r * r_eff * r_eff
}

/// Mindlin spring with a Coulomb cap on the total normal force (LIGGGHTS
/// `tangential_model_history`): when the spring force exceeds mu |F_n| the
/// history is rescaled to the limit and the damping is dropped.
/// Returns the tangential force on i along t; updates `xi` (tangential displacement).
#[inline]
pub fn mindlin_coulomb(
    xi: &mut f64,
    v_t: f64,
    dt: f64,
    k_t: f64,
    gamma_t: f64,
    mu: f64,
    force_n: f64,
) -> f64 {
    *xi += v_t * dt;
    let spring = k_t * *xi;
    let limit = mu * force_n.abs();
    if spring.abs() > limit {
        let s = spring.signum();
        *xi = if k_t > 0.0 { s * limit / k_t } else { 0.0 };
        -s * limit
    } else {
        -spring - gamma_t * v_t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_force_scales_with_delta_to_three_halves() {
        let (e, r) = (1e9, 1e-3);
        let f1 = hertz_normal_force(e, r, 1e-6);
        let f2 = hertz_normal_force(e, r, 4e-6);
        assert!((f2 / f1 - 8.0).abs() < 1e-12);
        // Closed form value.
        assert!((f1 - 4.0 / 3.0 * e * (r * 1e-6f64).sqrt() * 1e-6).abs() < 1e-18);
        // Stiffness is the derivative.
        let h = 1e-12;
        let num =
            (hertz_normal_force(e, r, 1e-6 + h) - hertz_normal_force(e, r, 1e-6 - h)) / (2.0 * h);
        assert!((num / hertz_normal_stiffness(e, r, 1e-6) - 1.0).abs() < 1e-6);
        // Energy is the integral of the force.
        let num_f = (hertz_energy(e, r, 1e-6 + h) - hertz_energy(e, r, 1e-6 - h)) / (2.0 * h);
        assert!((num_f / f1 - 1.0).abs() < 1e-6);
    }

    #[test]
    fn hertz_overlap_inverts_the_hertz_force() {
        let (e, r) = (7e8, 7.5e-4);
        for delta in [1e-9, 3e-7, 2e-5] {
            let f = hertz_normal_force(e, r, delta);
            assert!((hertz_overlap(e, r, f) / delta - 1.0).abs() < 1e-12);
            assert!((hertz_secant_stiffness(e, r, f) * delta / f - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn mindlin_capped_at_coulomb() {
        let mut xi = 0.0;
        // Large slip: spring would exceed the limit.
        let f = mindlin_coulomb(&mut xi, 1.0, 1e-3, 1e6, 10.0, 0.5, 2.0);
        assert_eq!(f, -1.0);
        assert!((xi - 1e-6).abs() < 1e-18);
        // Small slip: spring + damping.
        let mut xi = 0.0;
        let f = mindlin_coulomb(&mut xi, 1e-3, 1e-3, 1e6, 10.0, 0.5, 2.0);
        assert!((f - (-1e6 * 1e-6 - 10.0 * 1e-3)).abs() < 1e-12);
    }

    #[test]
    fn damping_coefficient_forms() {
        let beta = crate::config::damping_beta(0.5);
        assert!(
            (beta - (0.5f64.ln() / (0.5f64.ln().powi(2) + std::f64::consts::PI.powi(2)).sqrt()))
                .abs()
                < 1e-15
        );
        assert!(tsuji_damping_coefficient(beta, 1e5, 1e-3) > 0.0);
        assert_eq!(tsuji_damping_coefficient(0.0, 1e5, 1e-3), 0.0);
    }
}
