//! Packet error from the signal-to-interference-and-noise ratio: each modulation's bit error
//! curve ([`Modulation`] names the sources), and a frame lost when any of its bits is.

use model::phy::Modulation;

/// Bit error rate of `modulation` at `sinr` (linear, not dB), 0..0.5.
pub fn bit_error_rate(modulation: Modulation, sinr: f64) -> f64 {
    if sinr.is_nan() {
        return 0.5;
    }
    let sinr = sinr.max(0.0);
    let ber = match modulation {
        Modulation::Oqpsk => oqpsk_802154(sinr),
        Modulation::Bpsk => q_function((2.0 * sinr).sqrt()),
        Modulation::Fsk => 0.5 * (-sinr / 2.0).exp(),
    };
    ber.clamp(0.0, 0.5)
}

/// The SINR (linear) above which `modulation`'s bit error rate is below 1e-16, so that any
/// frame's error chance is nothing a draw could tell from 0: found once by bisection.
pub fn clear_sinr(modulation: Modulation) -> f64 {
    let (mut low, mut high) = (0.0f64, 1e4f64);
    for _ in 0..200 {
        let mid = 0.5 * (low + high);
        if bit_error_rate(modulation, mid) < 1e-16 {
            high = mid;
        } else {
            low = mid;
        }
    }
    high
}

/// Chance that a frame of `bits` is lost at `sinr` (linear): 1 − (1 − BER)^bits, the bits'
/// errors taken as independent.
pub fn packet_error_rate(modulation: Modulation, sinr: f64, bits: u64) -> f64 {
    let ber = bit_error_rate(modulation, sinr);
    // ln_1p and exp_m1 keep a tiny BER's chance exact rather than 1 − 1.
    -((bits as f64) * (-ber).ln_1p()).exp_m1()
}

/// IEEE 802.15.4-2006 Annex E.4.1.8: BER = (8/15)(1/16) Σ_{k=2}^{16} (−1)^k C(16,k)
/// exp(20·SINR·(1/k − 1)); 0.5 at SINR 0, where the binomials sum to 15. The terms reach
/// C(16,8) = 12870, so the alternating sum is good to about 1e-12 absolute, far below any
/// error rate that matters.
fn oqpsk_802154(sinr: f64) -> f64 {
    let mut sum = 0.0;
    let mut binomial = 1.0f64; // C(16, 0)
    for k in 1..=16u32 {
        binomial = binomial * f64::from(17 - k) / f64::from(k);
        if k < 2 {
            continue;
        }
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        sum += sign * binomial * (20.0 * sinr * (1.0 / f64::from(k) - 1.0)).exp();
    }
    (8.0 / 15.0) * (1.0 / 16.0) * sum
}

/// The Gaussian tail Q(x) = ½·erfc(x/√2).
fn q_function(x: f64) -> f64 {
    0.5 * erfc(x / core::f64::consts::SQRT_2)
}

/// The complementary error function: the Taylor series of erf below 2, the continued
/// fraction of erfc above (both about 1e-14 relative; the test holds them to reference
/// values).
fn erfc(x: f64) -> f64 {
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 2.0 {
        // erf by its Taylor series: 2/√π Σ (−1)^n x^(2n+1) / (n! (2n+1)).
        let mut term = x;
        let mut sum = x;
        let x2 = x * x;
        let mut n = 0.0;
        while term.abs() > 1e-17 * sum.abs() {
            n += 1.0;
            term *= -x2 / n;
            sum += term / (2.0 * n + 1.0);
        }
        1.0 - sum * 2.0 / core::f64::consts::PI.sqrt()
    } else {
        // Lentz's continued fraction: erfc x = exp(−x²)/√π · 1/(x + 1/2/(x + 1/(x + 3/2/(x + …)))).
        let mut f = 0.0;
        for k in (1..=60).rev() {
            f = (f64::from(k) / 2.0) / (x + f);
        }
        (-x * x).exp() / core::f64::consts::PI.sqrt() / (x + f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db(x_db: f64) -> f64 {
        10f64.powf(x_db / 10.0)
    }

    #[test]
    fn bpsk_matches_the_textbook_table() {
        // Q(√(2·Eb/N0)): the values every digital communications text tabulates.
        for (eb_n0_db, ber) in [
            (0.0, 7.8650e-2),
            (4.0, 1.2501e-2),
            (6.0, 2.3883e-3),
            (8.0, 1.9091e-4),
            (9.6, 1.0e-5),
            (10.0, 3.8721e-6),
        ] {
            let got = bit_error_rate(Modulation::Bpsk, db(eb_n0_db));
            assert!(
                ((got - ber) / ber).abs() < 0.03,
                "{eb_n0_db} dB: {got} against {ber}"
            );
        }
    }

    #[test]
    fn the_complementary_error_function_is_exact_across_its_branches() {
        // Reference values of erfc (Abramowitz and Stegun, table 7.1, and erfc(3)).
        for (x, want) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (1.9, 0.007_209_570_764_742_5),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
        ] {
            let got = erfc(x);
            assert!(
                ((got - want) / want).abs() < 1e-9,
                "erfc({x}) = {got}, not {want}"
            );
        }
        assert!((erfc(-1.0) - (2.0 - 0.157_299_207_050_285_1)).abs() < 1e-14);
    }

    #[test]
    fn non_coherent_fsk_is_half_the_exponential() {
        assert_eq!(bit_error_rate(Modulation::Fsk, 0.0), 0.5);
        let at_12_db = bit_error_rate(Modulation::Fsk, db(12.0));
        assert!((at_12_db - 0.5 * (-db(12.0) / 2.0).exp()).abs() < 1e-18);
        assert!((at_12_db - 1.809e-4).abs() < 0.001e-4, "{at_12_db}");
    }

    #[test]
    fn the_802154_curve_falls_from_half_to_nothing_within_a_few_db() {
        // The standard's curve (its Figure E.2): BER about 1e-1 near −5 dB, 1e-4 near 0 dB,
        // nothing above 3 dB.
        let ber = |x_db: f64| bit_error_rate(Modulation::Oqpsk, db(x_db));
        assert!(ber(-10.0) > 0.2, "{}", ber(-10.0));
        assert!((1e-2..0.2).contains(&ber(-5.0)), "{}", ber(-5.0));
        assert!((1e-5..1e-3).contains(&ber(0.0)), "{}", ber(0.0));
        assert!(ber(3.0) < 1e-7, "{}", ber(3.0));
        // It only falls.
        let mut last = 1.0;
        for tenth_db in -200..100 {
            let b = ber(f64::from(tenth_db) / 10.0);
            assert!(
                b <= last + 1e-15,
                "rises at {} dB",
                f64::from(tenth_db) / 10.0
            );
            last = b;
        }
    }

    #[test]
    fn a_frame_is_lost_when_any_bit_is() {
        let per = packet_error_rate(Modulation::Bpsk, db(6.0), 8 * 50);
        let ber = bit_error_rate(Modulation::Bpsk, db(6.0));
        assert!((per - (1.0 - (1.0 - ber).powi(400))).abs() < 1e-12);
        assert_eq!(packet_error_rate(Modulation::Fsk, f64::INFINITY, 1000), 0.0);
        assert!(packet_error_rate(Modulation::Fsk, 0.0, 1000) > 0.999_999);
        assert!(packet_error_rate(Modulation::Fsk, f64::NAN, 8) > 0.99);
    }
}

#[cfg(test)]
mod clear {
    use super::*;

    #[test]
    fn above_the_clear_sinr_no_bit_errs_and_just_below_some_may() {
        for m in [Modulation::Oqpsk, Modulation::Bpsk, Modulation::Fsk] {
            let clear = clear_sinr(m);
            assert!(bit_error_rate(m, clear) < 1e-16);
            assert!(bit_error_rate(m, clear * 0.99) >= 1e-16, "{m:?}");
        }
        // The textbook thresholds: BPSK near 15 dB (Q(7.94)), FSK near 18.3 dB.
        let db = |x: f64| 10.0 * x.log10();
        assert!((db(clear_sinr(Modulation::Bpsk)) - 15.0).abs() < 0.5);
        assert!((db(clear_sinr(Modulation::Fsk)) - 18.6).abs() < 0.5);
    }
}
