//! Particle state as struct of arrays, index = particle id (never re-sorted:
//! recordings and contact history key on it).

use crate::config::Scene;
use nalgebra::Vector2;

/// Sphere state, one entry per particle. Spheres of the quasi-2D slot: mass
/// 4/3 pi r^3 rho, inertia 0.4 m r^2, 3 DOF (x, y, rotation about z).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    /// Centres, m.
    pub pos: Vec<Vector2<f64>>,
    /// m/s
    pub vel: Vec<Vector2<f64>>,
    /// Force of the last evaluation, N.
    pub force: Vec<Vector2<f64>>,
    /// Rotation about z, rad.
    pub theta: Vec<f64>,
    /// rad/s
    pub omega: Vec<f64>,
    /// N m
    pub torque: Vec<f64>,
    /// m
    pub radius: Vec<f64>,
    /// kg
    pub mass: Vec<f64>,
    /// 1/kg
    pub inv_mass: Vec<f64>,
    /// kg m^2
    pub inertia: Vec<f64>,
    /// 1/(kg m^2)
    pub inv_inertia: Vec<f64>,
    /// Material id.
    pub material: Vec<u16>,
}

impl Particles {
    /// Build from a resolved scene.
    pub fn from_scene(scene: &Scene) -> Self {
        let s = &scene.particles;
        let n = s.len();
        let mut p = Particles::default();
        for k in 0..n {
            let r = s.radius[k];
            let rho = scene.materials[s.material[k] as usize].density;
            let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            let i = 0.4 * m * r * r;
            p.pos.push(Vector2::new(s.position[k][0], s.position[k][1]));
            p.vel.push(Vector2::new(s.velocity[k][0], s.velocity[k][1]));
            p.force.push(Vector2::zeros());
            p.theta.push(0.0);
            p.omega.push(s.omega[k]);
            p.torque.push(0.0);
            p.radius.push(r);
            p.mass.push(m);
            p.inv_mass.push(1.0 / m);
            p.inertia.push(i);
            p.inv_inertia.push(1.0 / i);
            p.material.push(s.material[k]);
        }
        p
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Translational + rotational kinetic energy, J.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for start in (0..self.len()).step_by(KE_BLOCK) {
            let mut block = 0.0;
            for k in start..(start + KE_BLOCK).min(self.len()) {
                block +=
                    particle_kinetic(self.mass[k], self.vel[k], self.inertia[k], self.omega[k]);
            }
            e += block;
        }
        e
    }

    /// Total linear momentum, kg m/s.
    pub fn momentum(&self) -> Vector2<f64> {
        let mut m = Vector2::zeros();
        for k in 0..self.len() {
            m += self.mass[k] * self.vel[k];
        }
        m
    }
}

/// Particles per block of a kinetic-energy sum: each block is summed in
/// particle order and the blocks in block order, so the total has the same
/// bits however threads split the particles (at block boundaries).
pub const KE_BLOCK: usize = 64;

/// Kinetic energy of one particle (translation and spin), J.
#[inline(always)]
pub fn particle_kinetic(mass: f64, vel: Vector2<f64>, inertia: f64, omega: f64) -> f64 {
    0.5 * mass * vel.norm_squared() + 0.5 * inertia * omega * omega
}
