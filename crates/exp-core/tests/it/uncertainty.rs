use exp_core::na::{Matrix3, Vector3};
use exp_core::strategies::{covariance, pose_cloud, se2};
use exp_core::{
    Global, Object, PoseGaussian, Se2, SigmaParams, Stationary, Welford, pose_difference,
    wrap_angle,
};
use proptest::prelude::*;

/// The two-pass reference: unwrap every angle next to the first sample (valid for clouds in
/// a half circle), then the textbook mean and unbiased covariance.
fn two_pass(xs: &[Vector3<f64>]) -> (Vector3<f64>, Matrix3<f64>) {
    let t0 = xs[0].z;
    let unwrapped: Vec<Vector3<f64>> = xs
        .iter()
        .map(|x| Vector3::new(x.x, x.y, t0 + wrap_angle(x.z - t0)))
        .collect();
    let n = xs.len() as f64;
    let mean = unwrapped.iter().sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for x in &unwrapped {
        let d = x - mean;
        cov += d * d.transpose();
    }
    if xs.len() > 1 {
        cov /= n - 1.0;
    } else {
        cov = Matrix3::zeros();
    }
    (Vector3::new(mean.x, mean.y, wrap_angle(mean.z)), cov)
}

fn welford(xs: &[Vector3<f64>]) -> Welford {
    let mut w = Welford::new();
    for x in xs {
        w.push_vector(x);
    }
    w
}

fn mat_close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
    (a - b).abs().max() <= tol * (1.0 + b.abs().max())
}

fn mean_close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64) -> bool {
    pose_difference(a, b).abs().max() <= tol
}

/// Cloud centres, a third of them right on the +-pi seam.
fn centre() -> impl Strategy<Value = Vector3<f64>> {
    (
        -5.0..5.0f64,
        -5.0..5.0f64,
        prop_oneof![Just(std::f64::consts::PI), -3.2..3.2f64],
    )
        .prop_map(|(x, y, t)| Vector3::new(x, y, wrap_angle(t)))
}

fn cloud() -> impl Strategy<Value = Vec<Vector3<f64>>> {
    (centre(), 0.01..1.2f64).prop_flat_map(|(c, s)| pose_cloud(c, s, 1..60))
}

proptest! {
    /// Eq. 1 and 2 incrementally equal the batch statistics, across the +-pi seam too.
    #[test]
    fn welford_equals_two_pass(xs in cloud()) {
        let w = welford(&xs);
        let (mean, cov) = two_pass(&xs);
        prop_assert_eq!(w.count(), xs.len() as u64);
        prop_assert!(mean_close(&w.mean(), &mean, 1e-9), "{} vs {}", w.mean(), mean);
        prop_assert!(mat_close(&w.covariance(), &cov, 1e-9), "{} vs {}", w.covariance(), cov);
    }

    /// A cloud straddling theta = +-pi has the small variance of its spread, not ~pi^2.
    #[test]
    fn seam_straddling_cloud_has_small_angle_variance(xs in pose_cloud(Vector3::new(0.0, 0.0, std::f64::consts::PI), 0.1, 2..40)) {
        let w = welford(&xs);
        prop_assert!(w.covariance()[(2, 2)] <= 0.1 * 0.1 * 2.0);
        prop_assert!(wrap_angle(w.mean().z - std::f64::consts::PI).abs() <= 0.1);
    }

    /// Chan's parallel merge equals one accumulator over both sets.
    #[test]
    fn merge_equals_single_pass(xs in cloud(), split in 0.0..1.0f64) {
        let k = ((xs.len() as f64) * split) as usize;
        let (a, b) = xs.split_at(k);
        let merged = welford(a).merge(&welford(b));
        let whole = welford(&xs);
        prop_assert_eq!(merged.count(), whole.count());
        prop_assert!(mean_close(&merged.mean(), &whole.mean(), 1e-9));
        prop_assert!(mat_close(&merged.covariance(), &whole.covariance(), 1e-9));
    }

    /// The covariance is symmetric positive semi-definite, and survives a serde round trip
    /// with its count so it can keep updating.
    #[test]
    fn covariance_is_psd_and_state_persists(xs in cloud(), extra in cloud()) {
        let w = welford(&xs);
        let c = w.covariance();
        prop_assert!(mat_close(&c, &c.transpose(), 1e-15));
        let min = c.symmetric_eigenvalues().min();
        prop_assert!(min >= -1e-12 * (1.0 + c.abs().max()), "eigenvalue {min}");
        let json = serde_json::to_string(&w).unwrap();
        let mut back: Welford = serde_json::from_str(&json).unwrap();
        let mut direct = w;
        for x in &extra {
            back.push_vector(x);
            direct.push_vector(x);
        }
        prop_assert_eq!(back, direct);
    }

    /// The 7 sigma points reproduce the mean and the covariance (weighted, angle-wrapped).
    #[test]
    fn sigma_points_reproduce_the_gaussian(c in centre(), p in covariance(0.3), kappa in prop_oneof![Just(0.0), 0.0..3.0f64]) {
        let mean = Se2::<Stationary, Object>::new(c.x, c.y, c.z).unwrap();
        let g = PoseGaussian::new(mean, p).unwrap();
        let pts = g.sigma_points(SigmaParams { kappa });
        prop_assert_eq!(pts.len(), 7);
        let wsum: f64 = pts.iter().map(|s| s.weight).sum();
        prop_assert!((wsum - 1.0).abs() < 1e-12);
        let mut m = Vector3::zeros();
        for s in &pts {
            m += pose_difference(&s.pose.to_vector(), &c) * s.weight;
        }
        prop_assert!(m.abs().max() < 1e-9, "mean offset {m}");
        let mut cov = Matrix3::zeros();
        for s in &pts {
            let d = pose_difference(&s.pose.to_vector(), &c);
            cov += d * d.transpose() * s.weight;
        }
        prop_assert!(mat_close(&cov, &p, 1e-9), "{cov} vs {p}");
    }

    /// Re-expressing the distribution in another frame equals the statistics of the
    /// re-expressed samples.
    #[test]
    fn transformed_matches_transformed_samples(xs in cloud(), g in se2::<Global, Stationary>()) {
        prop_assume!(xs.len() >= 2);
        let w = welford(&xs);
        let gauss: PoseGaussian<Stationary, Object> = w.gaussian().unwrap();
        let moved: Vec<Vector3<f64>> = xs
            .iter()
            .map(|x| (g * Se2::<Stationary, Object>::new_unchecked(x.x, x.y, x.z)).to_vector())
            .collect();
        let w2 = welford(&moved);
        let t = gauss.transformed(&g);
        prop_assert!(mean_close(&t.mean_vector(), &w2.mean(), 1e-9));
        prop_assert!(mat_close(t.covariance(), &w2.covariance(), 1e-9));
    }

    /// Mahalanobis distance: zero at the mean, the whitened norm elsewhere, and sigma points
    /// sit at sqrt(n + kappa).
    #[test]
    fn mahalanobis_of_sigma_points(c in centre(), p in covariance(0.3)) {
        let mean = Se2::<Stationary, Object>::new(c.x, c.y, c.z).unwrap();
        let g = PoseGaussian::new(mean, p).unwrap();
        prop_assert!(g.mahalanobis(&mean) < 1e-9);
        for s in &g.sigma_points(SigmaParams::default())[1..] {
            prop_assert!((g.mahalanobis(&s.pose) - 3f64.sqrt()).abs() < 1e-6);
        }
    }
}

proptest! {
    /// The surface points lie on the sigma points' ellipsoid, begin with the sigma points,
    /// and leave no direction of it (whitened) more than 28 degrees from one of them.
    #[test]
    fn surface_points_cover_the_sigma_ellipsoid(
        c in centre(),
        p in covariance(0.3),
        kappa in prop_oneof![Just(0.0), Just(6.0), 0.0..6.0f64],
        w in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64),
    ) {
        // A degenerate covariance has no ellipsoid to whiten (its points sit at the mean).
        prop_assume!(p.symmetric_eigenvalues().min() > 1e-12);
        let mean = Se2::<Stationary, Object>::new(c.x, c.y, c.z).unwrap();
        let g = PoseGaussian::new(mean, p).unwrap();
        let params = SigmaParams { kappa };
        let surface = g.surface_points(params);
        let sigma = g.sigma_points(params);
        for (s, sp) in surface.iter().zip(&sigma[1..]) {
            prop_assert!(s.distance(&sp.pose) < 1e-12 && s.angle_to(&sp.pose) < 1e-12);
        }
        let r = (3.0 + kappa).sqrt();
        for s in &surface {
            prop_assert!((g.mahalanobis(s) - r).abs() < 1e-6, "{}", g.mahalanobis(s));
        }
        // Whitened directions: L^-1 (point - mean) / r, with L the symmetric square root.
        let eig = exp_core::na::SymmetricEigen::new(p);
        let inv_sqrt = eig.eigenvectors
            * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt()))
            * eig.eigenvectors.transpose();
        let u = Vector3::new(w.0, w.1, w.2);
        prop_assume!(u.norm() > 1e-3);
        let u = u.normalize();
        let nearest = surface
            .iter()
            .map(|s| (inv_sqrt * pose_difference(&s.to_vector(), &c) / r).dot(&u))
            .fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(nearest.acos().to_degrees() < 28.0, "{} degrees", nearest.acos().to_degrees());
    }
}

proptest! {
    /// The root turns with the distribution and commutes with adding equal spreads in x and
    /// y: a root computed once in the stationary frame gives the surface points of the
    /// distribution seen from any frame, widened or not.
    #[test]
    fn the_sigma_root_turns_with_the_distribution(
        c in centre(),
        p in covariance(0.3),
        frame in se2(),
        floor in (0.0..0.1f64, 0.0..0.2f64),
        kappa in 0.0..6.0f64,
    ) {
        let mean = Se2::<Stationary, Object>::new(c.x, c.y, c.z).unwrap();
        let g = PoseGaussian::new(mean, p).unwrap();
        let g_s: Se2<Global, Stationary> = frame;
        let params = SigmaParams { kappa };
        let std = [floor.0, floor.0, floor.1];
        let direct = g.transformed(&g_s).with_added_std(&std).unwrap().surface_points(params);
        let root = g.with_added_std(&std).unwrap().sigma_root(params);
        let (sn, cs) = g_s.theta().sin_cos();
        let j = Matrix3::new(cs, -sn, 0.0, sn, cs, 0.0, 0.0, 0.0, 1.0);
        let turned = PoseGaussian::<Global, Object>::surface_points_at(
            &(g_s * mean),
            &(j * root * j.transpose()),
        );
        for (a, b) in direct.iter().zip(&turned) {
            prop_assert!(a.distance(b) < 1e-9 && a.angle_to(b) < 1e-9, "{a:?} against {b:?}");
        }
        // One at a time, the same points to the bit.
        let one_by_one: Vec<_> = PoseGaussian::<Global, Object>::surface_points_iter(
            &(g_s * mean),
            &(j * root * j.transpose()),
        )
        .collect();
        prop_assert_eq!(one_by_one.len(), 26);
        for (a, b) in one_by_one.iter().zip(&turned) {
            prop_assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits));
        }
    }
}

#[test]
fn degenerate_covariance_is_handled() {
    let mean = Se2::<Stationary, Object>::new(1.0, 0.0, 0.0).unwrap();
    let g = PoseGaussian::certain(mean);
    let pts = g.sigma_points(SigmaParams::default());
    assert!(pts.iter().all(|s| s.pose.distance(&mean) < 1e-12));
    assert_eq!(g.mahalanobis(&mean), 0.0);
    let off = Se2::<Stationary, Object>::new(1.1, 0.0, 0.0).unwrap();
    assert_eq!(g.mahalanobis(&off), f64::INFINITY);
    // Only x varies: deviations in y are infinitely unlikely, in x finite.
    let gx =
        PoseGaussian::new(mean, Matrix3::from_diagonal(&Vector3::new(0.01, 0.0, 0.0))).unwrap();
    assert!((gx.mahalanobis(&off) - 1.0).abs() < 1e-9);
    let offy = Se2::<Stationary, Object>::new(1.0, 0.1, 0.0).unwrap();
    assert_eq!(gx.mahalanobis(&offy), f64::INFINITY);
    // A floor makes it finite.
    let floored = gx.with_floor(&(Matrix3::identity() * 1e-4)).unwrap();
    assert!(floored.mahalanobis(&offy).is_finite());
}

#[test]
fn bad_covariances_are_rejected() {
    let mean = Se2::<Global, Object>::identity();
    let asym = Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(PoseGaussian::new(mean, asym).is_err());
    let neg = Matrix3::from_diagonal(&Vector3::new(1.0, -0.1, 1.0));
    assert!(PoseGaussian::new(mean, neg).is_err());
    let nan = Matrix3::from_diagonal(&Vector3::new(1.0, f64::NAN, 1.0));
    assert!(PoseGaussian::new(mean, nan).is_err());
}

#[test]
fn ellipse_axes() {
    let mean = Se2::<Global, Object>::new(2.0, 3.0, 0.0).unwrap();
    let p = Matrix3::from_diagonal(&Vector3::new(0.04, 0.01, 0.0));
    let e = PoseGaussian::new(mean, p).unwrap().position_ellipse(2.0);
    assert!((e.semi_major - 0.4).abs() < 1e-12 && (e.semi_minor - 0.2).abs() < 1e-12);
    assert!(e.angle.sin().abs() < 1e-12);
    assert_eq!(e.center, [2.0, 3.0]);
}

#[test]
fn added_standard_deviations_equal_a_diagonal_floor() {
    let cov = Matrix3::new(0.01, 0.002, 0.0, 0.002, 0.02, 0.001, 0.0, 0.001, 0.03);
    let g = exp_core::PoseGaussian::<exp_core::Global, exp_core::Object>::new(
        exp_core::Se2::new(1.0, 2.0, 0.5).unwrap(),
        cov,
    )
    .unwrap();
    let std = [0.05, 0.04, 0.08];
    let floor = Matrix3::from_diagonal(&Vector3::new(0.05 * 0.05, 0.04 * 0.04, 0.08 * 0.08));
    let a = g.with_added_std(&std).unwrap();
    let b = g.with_floor(&floor).unwrap();
    assert_eq!(a.covariance(), b.covariance());
    assert_eq!(a.mean_vector(), g.mean_vector());
    assert!(g.with_added_std(&[0.0, -0.01, 0.0]).is_err());
    assert!(g.with_added_std(&[f64::NAN, 0.0, 0.0]).is_err());
}
