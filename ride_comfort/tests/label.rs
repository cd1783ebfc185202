//! ISO 2631-1 Annex C comfort labels.

use ride_comfort::{ComfortError, ComfortLabel};

/// Boundaries are the lower bounds of the next class (0.315, 0.5, 0.8, 1.25, 2 m/s²).
#[test]
fn boundaries_follow_lower_bound_of_next_class() {
    use ComfortLabel::*;
    let cases = [
        (0.0, NotUncomfortable),
        (0.3149, NotUncomfortable),
        (0.315, ALittleUncomfortable),
        (0.4999, ALittleUncomfortable),
        (0.5, FairlyUncomfortable),
        (0.7999, FairlyUncomfortable),
        (0.8, Uncomfortable),
        (1.2499, Uncomfortable),
        (1.25, VeryUncomfortable),
        (1.9999, VeryUncomfortable),
        (2.0, ExtremelyUncomfortable),
        (40.0, ExtremelyUncomfortable),
        (f64::INFINITY, ExtremelyUncomfortable),
    ];
    for (aw, label) in cases {
        assert_eq!(ComfortLabel::from_weighted_rms(aw).unwrap(), label, "{aw}");
    }
    assert!(NotUncomfortable < ALittleUncomfortable && VeryUncomfortable < ExtremelyUncomfortable);
}

#[test]
fn invalid_values_are_errors() {
    for aw in [f64::NAN, -0.1] {
        assert!(matches!(
            ComfortLabel::from_weighted_rms(aw),
            Err(ComfortError::InvalidParameter { .. })
        ));
    }
}

#[test]
fn display_gives_the_standard_words_and_serde_is_snake_case() {
    let label = ComfortLabel::from_weighted_rms(0.4).unwrap();
    assert_eq!(label.to_string(), "a little uncomfortable");
    assert_eq!(
        ComfortLabel::ExtremelyUncomfortable.to_string(),
        "extremely uncomfortable"
    );
    assert_eq!(
        ComfortLabel::NotUncomfortable.to_string(),
        "not uncomfortable"
    );
    assert_eq!(
        serde_json::to_string(&label).unwrap(),
        "\"a_little_uncomfortable\""
    );
    let back: ComfortLabel = serde_json::from_str("\"very_uncomfortable\"").unwrap();
    assert_eq!(back, ComfortLabel::VeryUncomfortable);
}

#[test]
fn ids_round_trip_and_match_serde() {
    for l in ride_comfort::ComfortLabel::ALL {
        assert_eq!(ride_comfort::ComfortLabel::from_id(l.id()), Some(l));
        assert_eq!(
            serde_json::to_string(&l).unwrap(),
            format!("\"{}\"", l.id())
        );
    }
    assert_eq!(ride_comfort::ComfortLabel::from_id("comfy"), None);
}
