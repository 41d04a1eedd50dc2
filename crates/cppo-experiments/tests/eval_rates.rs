//! Evaluation rows: the four outcome rates sum to 100 % (exactly as counts, and after the
//! rounding used for display), for every driver and for arbitrary counts.

use cppo_env::evaluate::OutcomeSummary;
use cppo_experiments::evaluation::{evaluate_driver, DriverSpec, EvalRow};
use proptest::prelude::*;

fn assert_row_sums_to_100(r: &EvalRow) {
    let sum = r.success + r.collision + r.timeout + r.offroad;
    assert!((sum - 100.0).abs() < 1e-9, "{r:?}");
    let rounded: i64 = r
        .rounded_rates(1)
        .iter()
        .map(|x| (x * 10.0).round() as i64)
        .sum();
    assert_eq!(rounded, 1000, "{r:?}");
    assert_eq!(r.counts().iter().sum::<usize>(), r.episodes);
}

#[test]
fn rule_and_random_driver_rows_sum_to_100() {
    for spec in [DriverSpec::Rule, DriverSpec::Random] {
        let rep = evaluate_driver(&spec, None, &[0, 3, 6], 13, 4).unwrap();
        assert_eq!(
            rep.rows.iter().map(|r| r.n_sv).collect::<Vec<_>>(),
            [0, 3, 6]
        );
        for r in &rep.rows {
            assert_eq!(r.episodes, 13);
            assert_row_sums_to_100(r);
        }
    }
}

#[test]
fn evaluation_is_deterministic_and_the_seed_matters() {
    let a = evaluate_driver(&DriverSpec::Random, None, &[2], 30, 1).unwrap();
    let b = evaluate_driver(&DriverSpec::Random, None, &[2], 30, 1).unwrap();
    let c = evaluate_driver(&DriverSpec::Random, None, &[2], 30, 2).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.rows[0].mean_return, c.rows[0].mean_return);
}

proptest! {
    #[test]
    fn any_counts_give_rows_that_sum_to_100(s in 0usize..300, c in 0usize..300, t in 0usize..300, o in 0usize..300) {
        prop_assume!(s + c + t + o > 0);
        let summary = OutcomeSummary {
            episodes: s + c + t + o,
            success: s,
            collision: c,
            timeout: t,
            offroad: o,
            mean_time_to_goal_s: None,
            mean_return: 0.0,
        };
        let row = EvalRow::from_summary(1, &summary);
        assert_row_sums_to_100(&row);
        prop_assert_eq!(row.counts(), [s, c, t, o]);
    }
}
