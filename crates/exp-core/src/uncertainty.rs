//! Pose uncertainty: a Gaussian over (x, y, theta), its sigma points, and the Welford
//! accumulator that builds it from observed final poses (paper, Eq. 1 and 2).
//!
//! Angles live on the circle. Every deviation from a mean angle is wrapped to (-pi, pi]
//! before it is squared or averaged, so a cloud of poses straddling theta = +-pi has a small
//! variance. This is exact (equal to a two-pass computation on the unwrapped angles) as long
//! as the observed angles fit in an arc shorter than pi, which holds for any outcome cloud a
//! Gaussian describes usefully.

use std::marker::PhantomData;

use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frame::{Se2, wrap_angle};

/// Relative tolerance for symmetry and for eigenvalues that count as zero.
const PSD_TOL: f64 = 1e-9;
/// Negative eigenvalues smaller in magnitude than this (m^2, rad^2: a nanometre squared)
/// are rounding noise whatever the matrix's scale.
const PSD_ABS_FLOOR: f64 = 1e-18;

/// The difference `a - b` of two `(x, y, theta)` vectors with the angle wrapped.
#[must_use]
pub fn pose_difference(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(a.x - b.x, a.y - b.y, wrap_angle(a.z - b.z))
}

/// A Gaussian over the pose "A from B": mean `(x, y, theta)` and a 3x3 covariance, the
/// position part in metres squared, theta in radians squared.
///
/// The covariance is symmetric positive semi-definite. It may be degenerate (a pose seen
/// once has zero covariance): sigma points then collapse onto the mean along the degenerate
/// directions, and [`PoseGaussian::mahalanobis`] is infinite for any deviation along them
/// (0 for none). Add a floor with [`PoseGaussian::with_floor`] to model sensor noise.
pub struct PoseGaussian<A, B> {
    mean: Vector3<f64>,
    covariance: Matrix3<f64>,
    _frames: PhantomData<fn(B) -> A>,
}

impl<A, B> Clone for PoseGaussian<A, B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<A, B> Copy for PoseGaussian<A, B> {}
impl<A, B> PartialEq for PoseGaussian<A, B> {
    fn eq(&self, o: &Self) -> bool {
        self.mean == o.mean && self.covariance == o.covariance
    }
}
impl<A, B> std::fmt::Debug for PoseGaussian<A, B> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PoseGaussian")
            .field("mean", &self.mean)
            .field("covariance", &self.covariance)
            .finish()
    }
}

/// Parameters of the unscented transform's 2n + 1 = 7 sigma points (Julier and Uhlmann):
/// the points are the mean and `mean +- sqrt(n + kappa) * s_i`, where `s_i` are the columns
/// of a square root of the covariance; weights `kappa / (n + kappa)` for the mean and
/// `1 / (2 (n + kappa))` for the others.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SigmaParams {
    /// Spread parameter; the default `kappa = 0` gives `n + kappa = 3`, Julier's choice for
    /// Gaussians (it matches the fourth moment), putting the points at +-sqrt(3) sigma.
    pub kappa: f64,
}

impl Default for SigmaParams {
    fn default() -> Self {
        Self { kappa: 0.0 }
    }
}

/// One sigma point: a pose and its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SigmaPoint<A, B> {
    /// The pose.
    pub pose: Se2<A, B>,
    /// Its weight in the mean and covariance.
    pub weight: f64,
}

/// An ellipse in the plane (for drawing the position uncertainty).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipse {
    /// Centre, metres.
    pub center: [f64; 2],
    /// Semi-major axis, metres.
    pub semi_major: f64,
    /// Semi-minor axis, metres.
    pub semi_minor: f64,
    /// Angle of the major axis from the x axis, radians.
    pub angle: f64,
}

impl<A, B> PoseGaussian<A, B> {
    /// A Gaussian from a mean pose and a covariance, which is checked: finite, symmetric
    /// (to a relative 1e-9) and positive semi-definite. It is stored symmetrised.
    pub fn new(mean: Se2<A, B>, covariance: Matrix3<f64>) -> Result<Self> {
        check_covariance(&covariance)?;
        Ok(Self::new_unchecked(mean.to_vector(), covariance))
    }

    /// A Gaussian with no spread.
    #[must_use]
    pub fn certain(mean: Se2<A, B>) -> Self {
        Self::new_unchecked(mean.to_vector(), Matrix3::zeros())
    }

    pub(crate) fn new_unchecked(mean: Vector3<f64>, covariance: Matrix3<f64>) -> Self {
        Self {
            mean: Vector3::new(mean.x, mean.y, wrap_angle(mean.z)),
            covariance: (covariance + covariance.transpose()) * 0.5,
            _frames: PhantomData,
        }
    }

    /// The mean pose.
    #[must_use]
    pub fn mean(&self) -> Se2<A, B> {
        Se2::new_unchecked(self.mean.x, self.mean.y, self.mean.z)
    }

    /// The mean as `(x, y, theta)`.
    #[must_use]
    pub fn mean_vector(&self) -> Vector3<f64> {
        self.mean
    }

    /// The 3x3 covariance.
    #[must_use]
    pub fn covariance(&self) -> &Matrix3<f64> {
        &self.covariance
    }

    /// The same distribution with independent spreads added in quadrature: `std` is
    /// `(x m, y m, theta rad)` and the covariance gains `diag(std^2)`. As
    /// [`PoseGaussian::with_floor`] with a diagonal floor, but with no eigen-decomposition to
    /// check it (for hot loops). A negative or non-finite entry is an error.
    pub fn with_added_std(&self, std: &[f64; 3]) -> Result<Self> {
        if let Some(v) = std.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            return Err(Error::BadCovariance {
                reason: format!("an added standard deviation is {v}"),
            });
        }
        let mut covariance = self.covariance;
        for (i, v) in std.iter().enumerate() {
            covariance[(i, i)] += v * v;
        }
        Ok(Self::new_unchecked(self.mean, covariance))
    }

    /// The same distribution with `floor` added to the covariance (for example sensor noise).
    pub fn with_floor(&self, floor: &Matrix3<f64>) -> Result<Self> {
        check_covariance(floor)?;
        Ok(Self::new_unchecked(self.mean, self.covariance + floor))
    }

    /// The distribution expressed from another frame: for `c_from_a`, the pose `C from B`
    /// is `c_from_a * p`, an affine map of `(x, y, theta)`, so the result is exact:
    /// mean mapped, covariance `J P J^T` with `J = diag(R(c_from_a), 1)`.
    #[must_use]
    pub fn transformed<C>(&self, c_from_a: &Se2<C, A>) -> PoseGaussian<C, B> {
        let mean = *c_from_a * self.mean();
        let (s, c) = c_from_a.theta().sin_cos();
        let j = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        PoseGaussian::new_unchecked(mean.to_vector(), j * self.covariance * j.transpose())
    }

    /// A symmetric square root `S` with `S S^T = covariance`, from the eigen-decomposition
    /// (negative rounding noise in eigenvalues is clamped to zero).
    fn sqrt_covariance(&self) -> Matrix3<f64> {
        let eig = SymmetricEigen::new(self.covariance);
        let d = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
        eig.eigenvectors * Matrix3::from_diagonal(&d) * eig.eigenvectors.transpose()
    }

    /// The 7 sigma points: the mean first, then `+s_i`, `-s_i` for i = x, y, theta in turn.
    /// Their weighted mean and weighted covariance (deviations angle-wrapped) reproduce
    /// this Gaussian exactly, for any `kappa > -3`.
    #[must_use]
    pub fn sigma_points(&self, params: SigmaParams) -> [SigmaPoint<A, B>; 7] {
        let n_kappa = 3.0 + params.kappa;
        let s = self.sqrt_covariance() * n_kappa.sqrt();
        let w0 = params.kappa / n_kappa;
        let wi = 1.0 / (2.0 * n_kappa);
        let point = |v: Vector3<f64>, weight| SigmaPoint {
            pose: Se2::new_unchecked(v.x, v.y, v.z),
            weight,
        };
        let c = |i: usize| s.column(i).into_owned();
        [
            point(self.mean, w0),
            point(self.mean + c(0), wi),
            point(self.mean - c(0), wi),
            point(self.mean + c(1), wi),
            point(self.mean - c(1), wi),
            point(self.mean + c(2), wi),
            point(self.mean - c(2), wi),
        ]
    }

    /// 26 poses on the ellipsoid the sigma points lie on (squared Mahalanobis distance
    /// `3 + kappa` from the mean): the 6 sigma points (`sigma_points(params)[1..]`, in
    /// that order), then the 12 edge directions `(+-1, +-1, 0) / sqrt(2)` and so on, then
    /// the 8 corner directions `(+-1, +-1, +-1) / sqrt(3)`, each mapped through the same
    /// square root of the covariance.
    ///
    /// The sigma points reproduce the Gaussian's moments, but as a test of where the
    /// outcome may end they see only 6 directions: a pose as far out as they are (squared
    /// Mahalanobis distance `3 + kappa`) but in x and heading at once (with `kappa = 6`,
    /// 2.1 sigma in each) lies between them. A collision check at these
    /// 26 leaves no direction more than 28 degrees (in the whitened space) from a checked
    /// one, against 55 degrees for the sigma points.
    #[must_use]
    pub fn surface_points(&self, params: SigmaParams) -> [Se2<A, B>; 26] {
        surface_points_from(self.mean, &self.sigma_root(params))
    }

    /// The square root the sigma points and the surface points are laid out with: the
    /// covariance's symmetric square root times `sqrt(3 + kappa)`.
    ///
    /// It turns with the distribution: for the distribution seen from another frame
    /// ([`PoseGaussian::transformed`], covariance `J P J^T` with `J = diag(R, 1)`), the
    /// root is `J S J^T`, so a root computed once serves every frame; and where spreads
    /// equal in x and y are added ([`PoseGaussian::with_added_std`]) the order of turning
    /// and adding does not matter. With [`PoseGaussian::surface_points_at`] that saves the
    /// eigen-decomposition in loops that place one distribution many times.
    #[must_use]
    pub fn sigma_root(&self, params: SigmaParams) -> Matrix3<f64> {
        self.sqrt_covariance() * (3.0 + params.kappa).sqrt()
    }

    /// [`PoseGaussian::surface_points`] of a distribution with this mean and this root
    /// ([`PoseGaussian::sigma_root`]).
    #[must_use]
    pub fn surface_points_at(mean: &Se2<A, B>, root: &Matrix3<f64>) -> [Se2<A, B>; 26] {
        surface_points_from(mean.to_vector(), root)
    }

    /// [`PoseGaussian::surface_points_at`] one point at a time, in the same order and to
    /// the same bits: for a test that stops at the first point that fails, the points
    /// after it are never made.
    #[must_use]
    pub fn surface_points_iter(
        mean: &Se2<A, B>,
        root: &Matrix3<f64>,
    ) -> impl ExactSizeIterator<Item = Se2<A, B>> + use<A, B> {
        let (mean, root) = (mean.to_vector(), *root);
        (0..26).map(move |k| surface_point_from(&mean, &root, k))
    }

    /// Mahalanobis distance of `pose` from the mean, the angle difference wrapped.
    ///
    /// Degenerate directions (eigenvalues below 1e-9 of the largest, or exactly zero) use a
    /// pseudo-inverse: a deviation along them gives `f64::INFINITY`, none gives 0.
    #[must_use]
    pub fn mahalanobis(&self, pose: &Se2<A, B>) -> f64 {
        self.mahalanobis_squared(pose).sqrt()
    }

    /// The squared Mahalanobis distance (chi-square distributed with 3 degrees of freedom
    /// for poses drawn from this Gaussian).
    #[must_use]
    pub fn mahalanobis_squared(&self, pose: &Se2<A, B>) -> f64 {
        let d = pose_difference(&pose.to_vector(), &self.mean);
        let eig = SymmetricEigen::new(self.covariance);
        let max = eig.eigenvalues.max().max(0.0);
        let mut acc = 0.0;
        for i in 0..3 {
            let proj = eig.eigenvectors.column(i).dot(&d);
            let l = eig.eigenvalues[i];
            if l > PSD_TOL * max && l > 0.0 {
                acc += proj * proj / l;
            } else if proj.abs() > 1e-12 {
                return f64::INFINITY;
            }
        }
        acc
    }

    /// The `k`-sigma ellipse of the position part: points `p` with
    /// `(p - mu)^T P_xy^-1 (p - mu) = k^2`.
    #[must_use]
    pub fn position_ellipse(&self, k_sigma: f64) -> Ellipse {
        let pxy: Matrix2<f64> = self.covariance.fixed_view::<2, 2>(0, 0).into_owned();
        let eig = SymmetricEigen::new(pxy);
        let (imax, imin) = if eig.eigenvalues[0] >= eig.eigenvalues[1] {
            (0, 1)
        } else {
            (1, 0)
        };
        let v = eig.eigenvectors.column(imax);
        Ellipse {
            center: [self.mean.x, self.mean.y],
            semi_major: k_sigma * eig.eigenvalues[imax].max(0.0).sqrt(),
            semi_minor: k_sigma * eig.eigenvalues[imin].max(0.0).sqrt(),
            angle: v.y.atan2(v.x),
        }
    }

    /// Square root of the largest eigenvalue of the position covariance, metres.
    #[must_use]
    pub fn position_std_max(&self) -> f64 {
        self.position_ellipse(1.0).semi_major
    }

    /// Standard deviation of the angle, radians.
    #[must_use]
    pub fn theta_std(&self) -> f64 {
        self.covariance[(2, 2)].max(0.0).sqrt()
    }
}

fn check_covariance(p: &Matrix3<f64>) -> Result<()> {
    if p.iter().any(|v| !v.is_finite()) {
        return Err(Error::BadCovariance {
            reason: "it has a non-finite entry".into(),
        });
    }
    let scale = p.abs().max().max(f64::MIN_POSITIVE);
    if (p - p.transpose()).abs().max() > PSD_TOL * scale {
        return Err(Error::BadCovariance {
            reason: "it is not symmetric".into(),
        });
    }
    let min = SymmetricEigen::new((p + p.transpose()) * 0.5)
        .eigenvalues
        .min();
    // The absolute floor admits the rounding noise of an M2 built from identical
    // observations (entries ~1e-32, indefinite), which the relative test alone rejects.
    if min < -PSD_TOL * scale && min < -PSD_ABS_FLOOR {
        return Err(Error::BadCovariance {
            reason: format!("it has a negative eigenvalue {min:e}"),
        });
    }
    Ok(())
}

/// Welford's incremental mean and covariance of observed final poses (paper, Eq. 1 and 2),
/// angle-aware, without storing the samples.
///
/// Serialisable with its count, so a library can keep folding in new observations years
/// later. Two accumulators merge with the parallel formula of Chan, Golub and LeVeque.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Welford {
    count: u64,
    mean: Vector3<f64>,
    /// Sum of outer products of deviations from the running mean.
    m2: Matrix3<f64>,
}

impl Default for Welford {
    fn default() -> Self {
        Self::new()
    }
}

impl Welford {
    /// An empty accumulator.
    #[must_use]
    pub fn new() -> Self {
        Self {
            count: 0,
            mean: Vector3::zeros(),
            m2: Matrix3::zeros(),
        }
    }

    /// Restores an accumulator from stored state, checking it (finite, `M2` PSD, zero
    /// state when the count is zero).
    pub fn from_parts(count: u64, mean: Vector3<f64>, m2: Matrix3<f64>) -> Result<Self> {
        if mean.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "Welford mean",
                value: mean
                    .iter()
                    .copied()
                    .find(|v| !v.is_finite())
                    .unwrap_or(f64::NAN),
            });
        }
        check_covariance(&m2)?;
        if count == 0 && (mean != Vector3::zeros() || m2 != Matrix3::zeros()) {
            return Err(Error::Invalid {
                what: "Welford state".into(),
                reason: "count is 0 but mean or M2 is not zero".into(),
            });
        }
        Ok(Self {
            count,
            mean: Vector3::new(mean.x, mean.y, wrap_angle(mean.z)),
            m2,
        })
    }

    /// Folds in one observed pose (Eq. 1 and 2, incremental form):
    /// `delta = x - mean_{n-1}`, `mean_n = mean_{n-1} + delta / n`,
    /// `M2_n = M2_{n-1} + delta (x - mean_n)^T`, angles wrapped.
    pub fn push<A, B>(&mut self, pose: &Se2<A, B>) {
        self.push_vector(&pose.to_vector());
    }

    /// [`Welford::push`] for a raw `(x, y, theta)` vector.
    pub fn push_vector(&mut self, x: &Vector3<f64>) {
        self.count += 1;
        let n = self.count as f64;
        let delta = pose_difference(x, &self.mean);
        let mut mean = self.mean + delta / n;
        mean.z = wrap_angle(mean.z);
        let delta2 = pose_difference(x, &mean);
        self.m2 += delta * delta2.transpose();
        // Rounding makes delta * delta2^T slightly asymmetric; keep M2 exactly symmetric.
        self.m2 = (self.m2 + self.m2.transpose()) * 0.5;
        self.mean = mean;
    }

    /// Combines two accumulators as if every sample had gone into one (Chan et al.):
    /// `delta = mean_b - mean_a`, `mean = mean_a + delta n_b / n`,
    /// `M2 = M2_a + M2_b + delta delta^T n_a n_b / n`.
    #[must_use]
    pub fn merge(&self, other: &Self) -> Self {
        if other.count == 0 {
            return *self;
        }
        if self.count == 0 {
            return *other;
        }
        let na = self.count as f64;
        let nb = other.count as f64;
        let n = na + nb;
        let delta = pose_difference(&other.mean, &self.mean);
        let mut mean = self.mean + delta * (nb / n);
        mean.z = wrap_angle(mean.z);
        Self {
            count: self.count + other.count,
            mean,
            m2: self.m2 + other.m2 + delta * delta.transpose() * (na * nb / n),
        }
    }

    /// Number of poses folded in.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The running mean `(x, y, theta)`; zero when empty.
    #[must_use]
    pub fn mean(&self) -> Vector3<f64> {
        self.mean
    }

    /// The sum of squared deviations `M2`.
    #[must_use]
    pub fn m2(&self) -> Matrix3<f64> {
        self.m2
    }

    /// The unbiased sample covariance `M2 / (n - 1)`; zero for fewer than two samples.
    #[must_use]
    pub fn covariance(&self) -> Matrix3<f64> {
        if self.count < 2 {
            Matrix3::zeros()
        } else {
            self.m2 / (self.count as f64 - 1.0)
        }
    }

    /// The outcome distribution, or `None` before the first observation.
    #[must_use]
    pub fn gaussian<A, B>(&self) -> Option<PoseGaussian<A, B>> {
        (self.count > 0).then(|| PoseGaussian::new_unchecked(self.mean, self.covariance()))
    }
}

/// The 26 unit directions of [`PoseGaussian::surface_points`] in the whitened space, in
/// their order: the 6 axes, the 12 edges, the 8 corners.
static SURFACE_DIRECTIONS: std::sync::LazyLock<[Vector3<f64>; 26]> =
    std::sync::LazyLock::new(|| {
        let (h, t) = (std::f64::consts::FRAC_1_SQRT_2, 1.0 / 3f64.sqrt());
        let mut dirs = [Vector3::zeros(); 26];
        let mut n = 0;
        let mut push = |v: Vector3<f64>| {
            dirs[n] = v;
            n += 1;
        };
        for i in 0..3 {
            for sign in [1.0, -1.0] {
                let mut v = Vector3::zeros();
                v[i] = sign;
                push(v);
            }
        }
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut v = Vector3::zeros();
                v[i] = a * h;
                v[j] = b * h;
                push(v);
            }
        }
        for a in [1.0, -1.0] {
            for b in [1.0, -1.0] {
                for c in [1.0, -1.0] {
                    push(Vector3::new(a * t, b * t, c * t));
                }
            }
        }
        dirs
    });

/// The 26 points of [`PoseGaussian::surface_points`] around `mean` (x, y, theta) through
/// the root `s`.
fn surface_points_from<A, B>(mean: Vector3<f64>, s: &Matrix3<f64>) -> [Se2<A, B>; 26] {
    std::array::from_fn(|k| surface_point_from(&mean, s, k))
}

/// Point `k` of [`surface_points_from`].
fn surface_point_from<A, B>(mean: &Vector3<f64>, s: &Matrix3<f64>, k: usize) -> Se2<A, B> {
    let v = mean + s * SURFACE_DIRECTIONS[k];
    Se2::new_unchecked(v.x, v.y, v.z)
}
