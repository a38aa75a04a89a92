//! The bonded-particle model of EDEM "Hertz-Mindlin with bonding"
//! (Potyondy & Cundall 2004 parallel bond, 2D form).
//!
//! Bonds form once, at t_BOND, between every pair whose centre distance is
//! within `contact_radius_ratio * (r_i + r_j)`; a broken bond never re-forms.
//! Forces start at zero and are updated incrementally each step:
//! `dFn = vn Sn A dt` (compression > 0, vn = approach speed),
//! `dFt = -vt St A dt` (vt = slip at the bond point, including omega x r),
//! `dM = -(omega_i - omega_j) Sn (J/2) dt` (bending; 2D has no twist).
//! The shear force is a scalar along t = (-n_y, n_x), so it turns with the bond;
//! no reference orientation is ever assumed (the LAMMPS `bpm/rotational` bug
//! of notes/dem.md finding 5 cannot happen).
//! Break when `sigma_c < -Fn/A + 2|M| R_B/J` (tension + bending) or
//! `tau_c < |Ft|/A` (shear). The paper's eq. 7 writes F_t in the normal test:
//! with it a bond in pure tension never breaks ([`BreakCriterion::PaperTypo`]
//! exists only so a test can show that).
//! No bond damping by default (EDEM documents none). `damping_ratio` > 0 adds
//! a dashpot in parallel with each spring (a documented deviation from EDEM):
//! `c = 2 zeta sqrt(m K)` on each spring, with m the inertia the spring sees
//! on its own coordinate (`bond_mode_inertias`). The dashpot
//! force acts on the particles but not in the break test (the cement's stress
//! is the elastic one), and it lowers the stability limit (see
//! [`critical_step`]). Hertz-Mindlin acts in parallel whenever the
//! spheres overlap (the contact list is independent).
//!
//! Modules: [`law`] (the constants, the break test and the bond law on
//! batches of bonds), [`set`] (the intact bonds as columns: creation,
//! evaluation into the particle sums, breaking), [`stability`] (the bond
//! graph's critical time step).

pub mod law;
pub mod set;
pub mod stability;

pub use law::{
    dashpot_coefficients, BondConstants, BondInputs, BondOut, BreakCriterion, BreakMode,
};
pub use set::{BondBreak, BondSet, Dashpots};
pub use stability::critical_step;
