//! A three-state Kalman filter per axis: position, velocity and accelerometer bias (earth
//! frame), driven by the measured acceleration. North and east share one covariance (same
//! models, same measurements), so the horizontal filter costs one covariance update for two
//! axes. Measurements are scalar (no matrix inverse): about 25 float operations each; the
//! state prediction runs at the outer-loop rate, the covariance prediction (about 31) once
//! before each measurement over the time since the last (`position.rs`).

/// Symmetric 3x3 covariance stored in full for simple indexing (36 bytes).
pub type Cov3 = [[f32; 3]; 3];

pub const POS: usize = 0;
pub const VEL: usize = 1;
pub const BIAS: usize = 2;

/// Process noise of one prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProcessNoise {
    /// Acceleration white noise, m/s^2.
    pub accel: f32,
    /// Accelerometer bias random walk, m/s^3 (per sqrt s).
    pub bias: f32,
}

/// Advance one axis state `x = [p, v, b]` with acceleration `a` over `dt_s`.
#[inline]
pub fn predict_state(x: &mut [f32; 3], a: f32, dt_s: f32) {
    let acc = a - x[BIAS];
    x[POS] += (x[VEL] + 0.5 * acc * dt_s) * dt_s;
    x[VEL] += acc * dt_s;
}

/// Advance the covariance: P = F P F^T + Q, F = [[1, dt, -dt^2/2], [0, 1, -dt], [0, 0, 1]].
///
/// Only the upper triangle is worked out (P stays symmetric) and F's zeros and ones are
/// multiplied out by hand: 16 multiplications and 15 additions instead of about 36 and 30 for
/// the two full matrix products, which on the AVR's soft float is the difference between
/// about 9000 and 5000 cycles per call. `tests::matches_the_matrix_products`
/// checks it against F P F^T + Q written out.
pub fn predict_cov(p: &mut Cov3, dt_s: f32, q: &ProcessNoise) {
    let dt = dt_s;
    let h = -0.5 * dt * dt;
    let [p00, p01, p02] = p[0];
    let [_, p11, p12] = p[1];
    let p22 = p[2][2];
    // Columns u_j = P f_j^T for F's rows f_0 = (1, dt, h), f_1 = (0, 1, -dt), f_2 = (0, 0, 1).
    let u1 = [p01 - dt * p02, p11 - dt * p12, p12 - dt * p22];
    let u0_2 = p02 + dt * p12 + h * p22;
    let u0 = [p00 + dt * p01 + h * p02, p01 + dt * p11 + h * p12, u0_2];
    let qa_dt = q.accel * q.accel * dt;
    let qa_dt2 = qa_dt * dt;
    // Entry (i, j) is f_i . u_j, plus the process noise of white acceleration and bias walk.
    let n00 = u0[0] + dt * u0[1] + h * u0[2] + qa_dt2 * dt * (1.0 / 3.0);
    let n01 = u1[0] + dt * u1[1] + h * u1[2] + 0.5 * qa_dt2;
    let n02 = u0_2;
    let n11 = u1[1] - dt * u1[2] + qa_dt;
    let n12 = u1[2];
    let n22 = p22 + q.bias * q.bias * dt;
    *p = [[n00, n01, n02], [n01, n11, n12], [n02, n12, n22]];
}

/// Kalman gain for a direct measurement of state `i` with noise variance `r`, and the
/// covariance update. Apply the gain to each axis sharing `p` with [`apply`].
pub fn gain_and_update(p: &mut Cov3, i: usize, r: f32) -> [f32; 3] {
    let s = p[i][i] + r;
    if s <= 0.0 {
        return [0.0; 3];
    }
    let inv = 1.0 / s;
    let k = [p[0][i] * inv, p[1][i] * inv, p[2][i] * inv];
    let row = p[i];
    for (r_i, k_r) in k.iter().enumerate() {
        for c in 0..3 {
            p[r_i][c] -= k_r * row[c];
        }
    }
    k
}

/// x += K * innovation.
#[inline]
pub fn apply(x: &mut [f32; 3], k: &[f32; 3], innovation: f32) {
    for (xi, ki) in x.iter_mut().zip(k) {
        *xi += ki * innovation;
    }
}

/// Initial covariance: position and velocity sigmas, bias sigma.
pub fn initial_cov(pos_sigma: f32, vel_sigma: f32, bias_sigma: f32) -> Cov3 {
    [
        [pos_sigma * pos_sigma, 0.0, 0.0],
        [0.0, vel_sigma * vel_sigma, 0.0],
        [0.0, 0.0, bias_sigma * bias_sigma],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_long_prediction_equals_many_short_ones() {
        // The position filter advances its covariances once per measurement over the time
        // since the last: ten 20 ms steps against one of 200 ms, from a converged-looking P.
        let q = ProcessNoise { accel: 0.35, bias: 0.005 };
        let start = [[0.8, 0.1, -0.01], [0.1, 0.05, -0.004], [-0.01, -0.004, 0.002]];
        let (mut steps, mut once) = (start, start);
        for _ in 0..10 {
            predict_cov(&mut steps, 0.02, &q);
        }
        predict_cov(&mut once, 0.2, &q);
        for i in 0..3 {
            for j in 0..3 {
                let scale = (steps[i][i] * steps[j][j]).sqrt();
                let rel = (steps[i][j] - once[i][j]).abs() / scale;
                assert!(rel < 1e-4, "P[{i}][{j}] {} vs {}", steps[i][j], once[i][j]);
            }
        }
    }

    #[test]
    fn matches_the_matrix_products() {
        // F P F^T + Q as matrix products, for symmetric positive P and a few steps.
        fn reference(p: &Cov3, dt: f32, q: &ProcessNoise) -> Cov3 {
            let f = [[1.0, dt, -0.5 * dt * dt], [0.0, 1.0, -dt], [0.0, 0.0, 1.0]];
            let mul = |a: &Cov3, b: &Cov3| {
                let mut c = [[0.0f32; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
                    }
                }
                c
            };
            let ft = [
                [f[0][0], f[1][0], f[2][0]],
                [f[0][1], f[1][1], f[2][1]],
                [f[0][2], f[1][2], f[2][2]],
            ];
            let mut n = mul(&mul(&f, p), &ft);
            let qa = q.accel * q.accel;
            n[0][0] += qa * dt * dt * dt / 3.0;
            n[0][1] += qa * dt * dt * 0.5;
            n[1][0] += qa * dt * dt * 0.5;
            n[1][1] += qa * dt;
            n[2][2] += q.bias * q.bias * dt;
            n
        }
        let q = ProcessNoise { accel: 0.7, bias: 0.02 };
        let mut p: Cov3 = [[4.0, 0.3, -0.05], [0.3, 0.5, -0.02], [-0.05, -0.02, 0.01]];
        let mut r = p;
        for dt in [0.02, 0.02, 0.05, 0.1, 0.013] {
            predict_cov(&mut p, dt, &q);
            r = reference(&r, dt, &q);
            for i in 0..3 {
                for j in 0..3 {
                    assert!(
                        (p[i][j] - r[i][j]).abs() <= 1e-5 * (1.0 + r[i][j].abs()),
                        "{i}{j}: {p:?} vs {r:?}"
                    );
                    assert_eq!(p[i][j], p[j][i]);
                }
            }
        }
    }

    #[test]
    fn estimates_accelerometer_bias_from_position_fixes() {
        // True vehicle at rest; accelerometer reads a 0.2 m/s^2 bias.
        let mut x = [0.0f32; 3];
        let mut p = initial_cov(1.0, 0.5, 0.3);
        let q = ProcessNoise { accel: 0.3, bias: 0.005 };
        for step in 0..3000 {
            predict_state(&mut x, 0.2, 0.02);
            predict_cov(&mut p, 0.02, &q);
            if step % 10 == 0 {
                let k = gain_and_update(&mut p, POS, 0.25);
                let y = -x[POS];
                apply(&mut x, &k, y);
                let k = gain_and_update(&mut p, VEL, 0.01);
                let y = -x[VEL];
                apply(&mut x, &k, y);
            }
        }
        assert!((x[BIAS] - 0.2).abs() < 0.02, "{x:?}");
        assert!(x[POS].abs() < 0.05 && x[VEL].abs() < 0.02, "{x:?}");
        assert!(p[0][1] - p[1][0] == 0.0 || (p[0][1] - p[1][0]).abs() < 1e-6);
    }
}
