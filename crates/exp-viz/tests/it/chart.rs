//! Charts: histogram bins (every finite sample is counted once, in the bin whose edges
//! hold it), and bar-chart labels that stay inside the picture.

use exp_viz::chart::{Bins, histogram};
use proptest::prelude::*;

/// The edges of bin `i`, from the definition of each kind of bins.
fn edges(bins: &Bins, i: usize) -> (f64, f64) {
    let n = bins.len() as f64;
    let f = |k: f64| k / n;
    match *bins {
        Bins::Linear { lo, hi, .. } => (
            lo + (hi - lo) * f(i as f64),
            lo + (hi - lo) * f(i as f64 + 1.0),
        ),
        Bins::Log { lo, hi, .. } => (
            lo * (hi / lo).powf(f(i as f64)),
            lo * (hi / lo).powf(f(i as f64 + 1.0)),
        ),
    }
}

fn check(bins: &Bins, samples: &[f64]) -> Result<(), TestCaseError> {
    let counts = bins.counts(samples);
    prop_assert_eq!(counts.len(), bins.len());
    let finite = samples.iter().filter(|v| v.is_finite()).count();
    prop_assert_eq!(counts.iter().sum::<usize>(), finite);
    let last = bins.len() - 1;
    for &v in samples.iter().filter(|v| v.is_finite()) {
        let i = bins.index(v).expect("finite samples have a bin");
        let (a, b) = edges(bins, i);
        // Inside its bin, with a relative slack for the rounding of the edges; or beyond
        // an end, in the end bin.
        let slack = 1e-9 * (a.abs() + b.abs() + 1.0);
        let inside = v >= a - slack && v <= b + slack;
        let (lo_edge, _) = edges(bins, 0);
        let (_, hi_edge) = edges(bins, last);
        let below = i == 0 && (v <= lo_edge || matches!(bins, Bins::Log { .. }) && v <= 0.0);
        let above = i == last && v >= hi_edge;
        prop_assert!(inside || below || above, "{v} in bin {i} [{a}, {b}]");
    }
    Ok(())
}

proptest! {
    #[test]
    fn linear_bins_count_every_sample_in_its_bin(
        lo in -100.0..100.0f64,
        width in 0.01..1000.0f64,
        n in 1usize..50,
        samples in proptest::collection::vec(-2000.0..2000.0f64, 0..200),
    ) {
        check(&Bins::Linear { lo, hi: lo + width, n }, &samples)?;
    }

    #[test]
    fn log_bins_count_every_sample_in_its_bin(
        lo_exp in -4.0..3.0f64,
        decades in 0.1..6.0f64,
        n in 1usize..50,
        samples in proptest::collection::vec(
            prop_oneof![1e-6..1e6f64, -1.0..=0.0f64, Just(f64::NAN), Just(f64::INFINITY)],
            0..200,
        ),
    ) {
        let lo = 10f64.powf(lo_exp);
        check(&Bins::Log { lo, hi: lo * 10f64.powf(decades), n }, &samples)?;
    }

    #[test]
    fn log_bins_over_the_samples_hold_them_inside(
        samples in proptest::collection::vec(1e-3..1e5f64, 1..100),
        n in 1usize..40,
    ) {
        let bins = Bins::log_over(&samples, n);
        let Bins::Log { lo, hi, .. } = bins else {
            return Err(TestCaseError::fail("log_over gives log bins"));
        };
        prop_assert!(lo > 0.0 && hi > lo);
        for &v in &samples {
            prop_assert!(v >= lo && v <= hi * (1.0 + 1e-12));
        }
        check(&bins, &samples)?;
    }
}

#[test]
fn a_log_histogram_spreads_heavy_tailed_times_and_names_what_it_counts() {
    // 90 plans near 10 ms, 10 near a second: equal bins over [0, 1000] put the 90 in the
    // first bar; log bins give each group its own bars, a decade apart.
    let times: Vec<f64> = (0..90)
        .map(|i| 8.0 + f64::from(i) * 0.05)
        .chain((0..10).map(|i| 900.0 + f64::from(i) * 20.0))
        .collect();
    let linear = Bins::Linear {
        lo: 0.0,
        hi: 1100.0,
        n: 30,
    }
    .counts(&times);
    assert_eq!(linear[0], 90);
    let log = Bins::log_over(&times, 30);
    let counts = log.counts(&times);
    assert_eq!(counts.iter().sum::<usize>(), 100);
    let first_bins: usize = counts[..5].iter().sum();
    let last_bins: usize = counts[25..].iter().sum();
    assert_eq!((first_bins, last_bins), (90, 10));

    let svg = histogram("Planning time", "milliseconds", "plans", &times, log);
    assert!(
        svg.contains(">plans</text>"),
        "the y axis names what is counted"
    );
    assert!(svg.contains("milliseconds (log scale)"));
    // Log ticks at powers of ten in range.
    assert!(svg.contains(">10</text>") && svg.contains(">100</text>"));
    assert!(svg.matches("<rect").count() > 3);
}

#[test]
fn a_range_of_one_value_gets_a_decade() {
    let Bins::Log { lo, hi, .. } = Bins::log_over(&[5.0, 5.0], 10) else {
        panic!("log bins");
    };
    assert!((hi / lo - 10.0).abs() < 1e-9 && lo < 5.0 && hi > 5.0);
    let Bins::Log { lo, hi, .. } = Bins::log_over(&[f64::NAN, -1.0], 10) else {
        panic!("log bins");
    };
    assert_eq!((lo, hi), (1.0, 10.0));
}

/// The x-axis labels of a histogram's SVG (those below the plot, at y = 336).
fn x_labels(svg: &str) -> Vec<String> {
    svg.lines()
        .filter(|l| l.contains("y=\"336.0\""))
        .filter_map(|l| Some(l.split('>').nth(1)?.split('<').next()?.to_owned()))
        .collect()
}

#[test]
fn counts_and_whole_numbers_are_labelled_as_whole_numbers() {
    // Re-plans per run: bins centred on 0..=4. The x labels are the whole numbers.
    let replans = [0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0];
    let svg = histogram(
        "Re-plans",
        "re-plans",
        "runs",
        &replans,
        Bins::Linear {
            lo: -0.5,
            hi: 4.5,
            n: 5,
        },
    );
    assert_eq!(x_labels(&svg), ["0", "1", "2", "3", "4"], "{svg}");
    // The count axis: whole numbers, four gridlines (the highest bar is 6: up to 8).
    for k in ["0", "2", "4", "6", "8"] {
        assert!(
            svg.contains(&format!("text-anchor=\"end\">{k}</text>")),
            "{k}: {svg}"
        );
    }
    // A count axis up to a round number: a highest bar of 351 gets gridlines 100 apart
    // (up to 400), not 88.
    let many: Vec<f64> = std::iter::repeat_n(1.0, 351).chain([3.0]).collect();
    let svg = histogram(
        "Re-plans",
        "re-plans",
        "runs",
        &many,
        Bins::Linear {
            lo: -0.5,
            hi: 4.5,
            n: 5,
        },
    );
    for k in ["0", "100", "200", "300", "400"] {
        assert!(
            svg.contains(&format!("text-anchor=\"end\">{k}</text>")),
            "{k}: {svg}"
        );
    }
    // Wide ranges get round steps; short ones the step's decimals, the end 0.3 included
    // (0.3 / 0.1 is 2.9999999999999996).
    let cases: [(f64, f64, usize, &[&str]); 3] = [
        (-0.5, 60.5, 61, &["0", "20", "40", "60"]),
        (0.0, 0.3, 3, &["0.0", "0.1", "0.2", "0.3"]),
        (
            100.0,
            101.0,
            4,
            &["100.0", "100.2", "100.4", "100.6", "100.8", "101.0"],
        ),
    ];
    for (lo, hi, n, expected) in cases {
        let svg = histogram("r", "x", "runs", &[lo], Bins::Linear { lo, hi, n });
        assert_eq!(x_labels(&svg), expected, "[{lo}, {hi}]");
    }
    // Log ticks at powers of ten, written without trailing zeros.
    let svg = histogram(
        "t",
        "ms",
        "plans",
        &[0.05, 2000.0],
        Bins::Log {
            lo: 0.05,
            hi: 2000.0,
            n: 20,
        },
    );
    assert_eq!(x_labels(&svg), ["0.1", "1", "10", "100", "1000"]);
}

#[test]
fn degenerate_ranges_are_labelled_at_their_ends_and_drawn() {
    let cases = [
        Bins::Log {
            lo: 0.0,
            hi: 10.0,
            n: 5,
        },
        Bins::Log {
            lo: 1.0,
            hi: f64::INFINITY,
            n: 5,
        },
        Bins::Log {
            lo: 5e-324,
            hi: 1e308,
            n: 5,
        },
        Bins::Log {
            lo: 10.0,
            hi: 1.0,
            n: 5,
        },
        Bins::Linear {
            lo: 0.0,
            hi: f64::INFINITY,
            n: 5,
        },
        Bins::Linear {
            lo: -1e308,
            hi: 1e308,
            n: 5,
        },
        Bins::Linear {
            lo: 0.0,
            hi: 1e-320,
            n: 5,
        },
        Bins::Linear {
            lo: 1.0,
            hi: 1.0,
            n: 5,
        },
        Bins::Linear {
            lo: f64::NAN,
            hi: 1.0,
            n: 5,
        },
        Bins::log_over(&[5e-324], 5),
        Bins::log_over(&[1e308], 5),
    ];
    for bins in cases {
        let svg = histogram("t", "x", "n", &[1.0, 5e-324, 1e308, f64::NAN], bins);
        let labels = x_labels(&svg);
        assert!((2..=90).contains(&labels.len()), "{bins:?}: {labels:?}");
    }
}

/// Every category label of a bar chart stays inside the picture, however long the names
/// (as the fifteen variant names of the ablation chart are): each label's text, turned 30
/// degrees and anchored at its end, reaches no further left than x = 0 and no lower than
/// the picture's height, at about 0.6 em per character.
#[test]
fn bar_chart_labels_stay_inside_the_picture() {
    use exp_viz::chart::bar_chart;
    for names in [
        vec!["full".to_owned(), "no-sigma".to_owned()],
        [
            "escape-on-after-guard",
            "escape-repeats-guarded",
            "full",
            "no-escape",
            "no-guard",
            "no-guide",
            "no-lookahead",
            "no-outcome-floor",
            "no-replan",
            "no-sigma",
            "no-tracking",
            "no-trend",
            "replan-after-guard",
            "seven-sigma",
            "with-variance-filter",
            // Longer than any variant's name: the bottom margin grows for it.
            "a-configuration-with-a-long-name",
        ]
        .map(str::to_owned)
        .to_vec(),
    ] {
        let values = vec![vec![0.5; names.len()]];
        let svg = bar_chart("t", "y", &names, &["a".to_owned()], &values, Some(1.0));
        let height: f64 = svg
            .split("height=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap();
        for name in &names {
            let line = svg
                .lines()
                .find(|l| l.contains("rotate(-30") && l.contains(&format!(">{name}<")))
                .unwrap_or_else(|| panic!("no label {name}"));
            let num = |key: &str| -> f64 {
                line.split(key)
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap()
                    .parse()
                    .unwrap()
            };
            let (x, y) = (num(" x=\""), num(" y=\""));
            let len = name.chars().count() as f64 * 11.0 * 0.6;
            let (sin, cos) = 30.0_f64.to_radians().sin_cos();
            assert!(x - len * cos >= 0.0, "{name} reaches x = {}", x - len * cos);
            assert!(
                y + len * sin <= height,
                "{name} reaches y = {}",
                y + len * sin
            );
        }
    }
}
