//! Standard normal draws by the ziggurat method (Marsaglia and Tsang, 2000, in the form of
//! Doornik's ZIGNOR, 2005, with Marsaglia and Tsang's constants for 256 layers): one 64-bit
//! draw and a comparison for 98.5 % of samples, where Box–Muller takes a logarithm, a square root and a cosine each. Sensors draw
//! a dozen normals per UAV and tick and turbulence three per UAV and physics step.
//!
//! The normal density under `f(x) = exp(−x²/2)` is covered by 256 layers of equal area
//! `V`: 255 rectangles and a base strip that holds the tail beyond `R`. A draw picks a layer
//! and a point along it; inside the part of the rectangle that lies under the curve it is
//! taken at once, else it is tested against the curve (the wedges) or drawn from the tail.

use super::Rng;

/// Layers.
const LAYERS: usize = 256;
/// Where the tail starts, for 256 layers.
const TAIL_START: f64 = 3.654_152_885_361_009;
/// Area of each layer under `exp(−x²/2)`, for 256 layers: what the edges were built from.
#[cfg(test)]
const LAYER_AREA: f64 = 0.004_928_673_233_99;

/// The layers' right edges `x[i]`, decreasing: `x[0]` is the base strip's width `V/f(R)`,
/// `x[1] = R`, then `x[i] = √(−2 ln(V/x[i−1] + f(x[i−1])))`, `x[256] = 0` (the test below
/// recomputes them). A constant, not a table built at start-up: read-only data of the binary
/// is one copy in memory shared by every agent, so it stays in the caches that a hundred
/// processes woken in turn every tick share; a draw reads two neighbouring entries.
#[rustfmt::skip]
const EDGE: [f64; LAYERS + 1] = [
    3.91075795953709, 3.654152885361009, 3.4492782985609645, 3.320244733839166,
    3.224575052047029, 3.14788928951715, 3.083526132001233, 3.0278377917686354,
    2.978603279880845, 2.9343668672078542, 2.894121053612348, 2.8571387308721325,
    2.822877396825325, 2.7909211740007858, 2.7609440052788226, 2.732685359042827,
    2.705933656121858, 2.680514643284522, 2.6562830375755024, 2.6331163936303246,
    2.6109105184875485, 2.589575986706995, 2.5690354526805366, 2.5492215503234608,
    2.530075232158517, 2.5115444416253423, 2.4935830412696807, 2.4761499396691433,
    2.4592083743333113, 2.4427253181989568, 2.426670984935726, 2.4110184138996855,
    2.3957431197804806, 2.380822795170626, 2.3662370567158186, 2.35196722737766,
    2.3379961487950314, 2.324308018869623, 2.31088825059985, 2.2977233489013296,
    2.284800802722946, 2.272108990226824, 2.259637095172218, 2.2473750329458078,
    2.235313384928328, 2.2234433400909057, 2.2117566428825444, 2.200245546609648,
    2.1889027716247207, 2.1777214677386416, 2.166695180352646, 2.1558178198750633,
    2.1450836340462036, 2.13448718284432, 2.1240233156878157, 2.113687150684934,
    2.103474055713147, 2.0933796311370503, 2.083399693996552, 2.0735302635169788,
    2.0637675478099564, 2.054107931648865, 2.044547965215733, 2.0350843537278087,
    2.025713947862033, 2.0164337349043717, 2.007240830558685, 1.9981324713565642,
    1.9891060076155713, 1.9801588968985984, 1.9712886979317696, 1.962493064942462,
    1.953769742382734, 1.945116560006754, 1.936531428273759, 1.9280123340507183,
    1.9195573365912288, 1.9111645637692822, 1.9028322085484464, 1.89455852566871,
    1.8863418285347764, 1.8781804862909777, 1.8700729210692368, 1.8620176053976323,
    1.8540130597581481, 1.8460578502831198, 1.8381505865807286, 1.8302899196806666,
    1.8224745400917832, 1.8147031759641676, 1.8069745913486934, 1.7992875845475802,
    1.79164098655001, 1.7840336595472763, 1.776464495522345, 1.768932414909078,
    1.7614363653167067, 1.753975320315455, 1.746548278279493, 1.739154261283669,
    1.7317923140507072, 1.7244615029457757, 1.7171609150155407, 1.709889657069006,
    1.702646854797614, 1.6954316519322385, 1.6882432094348587, 1.6810807047228233,
    1.6739433309237604, 1.6668302961592867, 1.6597408228557895, 1.6526741470806485,
    1.6456295179023603, 1.6386061967731111, 1.631603456932422, 1.6246205828305684,
    1.6176568695705342, 1.6107116223673337, 1.603784156023583, 1.5968737944202613,
    1.5899798700216485, 1.5831017233934714, 1.5762387027333329, 1.5693901634125345,
    1.5625554675284397, 1.555733983466555, 1.5489250854715355, 1.5421281532263476,
    1.5353425714388431, 1.5285677294350246, 1.521803020758293, 1.5150478427739924,
    1.508301596278572, 1.5015636851127065, 1.4948335157777184, 1.4881104970546544,
    1.4813940396253757, 1.4746835556950255, 1.467978458615231, 1.4612781625074078,
    1.4545820818855233, 1.4478896312776697, 1.441200224845798, 1.4345132760029464,
    1.4278281970272904, 1.4211443986723231, 1.4144612897724647, 1.4077782768433715,
    1.4010947636762026, 1.3944101509250713, 1.3877238356868846, 1.381035211072742,
    1.3743436657700305, 1.367648583594318, 1.3609493430301018, 1.3542453167594306,
    1.3475358711773593, 1.3408203658931521, 1.3340981532160836, 1.3273685776246247,
    1.32063097521773, 1.313884673146869, 1.3071289890273539, 1.3003632303274337,
    1.2935866937335176, 1.2867986644897864, 1.2799984157103332, 1.2731852076618437,
    1.2663582870146883, 1.2595168860601442, 1.2526602218912979, 1.245787495544998,
    1.2388978911020274, 1.231990574742445, 1.225064693752808, 1.2181193754817266,
    1.2111537262399112, 1.2041668301405601, 1.197157747875586, 1.1901255154228016,
    1.1830691426787607, 1.1759876120114898, 1.1688798767268338, 1.1617448594415742,
    1.1545814503558518, 1.1473885054167339, 1.1401648443639958, 1.132909248648337,
    1.1256204592112944, 1.118297174115063, 1.1109380460092495, 1.1035416794202682,
    1.0961066278476035, 1.0886313906495142, 1.0811144096988894, 1.0735540657878717,
    1.0659486747575067, 1.0582964833260065, 1.0505956645862071, 1.0428443131393705,
    1.0350404398286053, 1.0271819660307513, 1.0192667174605292, 1.0112924174349784,
    1.0032566795395914, 0.9951569996299431, 0.9869907470938463, 0.9787551552889378,
    0.9704473110588646, 0.9620641432176052, 0.9536024098755727, 0.9450586844625711,
    0.9364293402808969, 0.9277105333962348, 0.918898183643735, 0.909987953490769,
    0.9009752244551745, 0.8918550707267924, 0.8826222295789101, 0.8732710680824946,
    0.8637955455468269, 0.8541891710015606, 0.8444449549024237, 0.8345553540795188,
    0.8245122087452886, 0.8143066701280643, 0.8039291169826649, 0.7933690588331528,
    0.7826150232995888, 0.7716544242167394, 0.7604734064220832, 0.7490566620095817,
    0.7373872114258386, 0.7254461409013035, 0.7132122851820227, 0.7006618410975844,
    0.6877678927862577, 0.6744998228274365, 0.660822574234206, 0.6466957148843889,
    0.6320722363750246, 0.6168969899962355, 0.6011046177439404, 0.5846167660937223,
    0.567338257040473, 0.5491517023130268, 0.5299097206464951, 0.5094233295859334,
    0.48744396612175434, 0.46363433677176324, 0.43751840218666266, 0.40838913458800075,
    0.3751213328504657, 0.33573751918045946, 0.2861745917472605, 0.2152418959132738,
    0.0,
];

/// A standard normal draw from `rng`.
#[inline]
pub fn standard_normal(rng: &mut Rng) -> f64 {
    let bits = rng.next_u64();
    let (layer, u, x) = point(bits);
    // Within the next layer's edge the whole height of this layer is under the curve.
    if x.abs() < EDGE[layer + 1] {
        return x;
    }
    beyond_the_rectangle(rng, layer, u, x)
}

/// The layer from the low 8 bits of `bits`, the point along it (in −1..1) from the top 53,
/// and that point's `x`: no bit serves both.
#[inline(always)]
fn point(bits: u64) -> (usize, f64, f64) {
    let layer = (bits & 0xff) as usize;
    let u = 2.0 * ((bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)) - 1.0;
    (layer, u, u * EDGE[layer])
}

/// The 1.5 % of draws that fall outside their layer's rectangle: the wedge's test, the
/// tail, and new draws until one is taken. Out of line, so that the inlined fast path of
/// every caller stays a few instructions long.
#[cold]
#[inline(never)]
fn beyond_the_rectangle(rng: &mut Rng, mut layer: usize, mut u: f64, mut x: f64) -> f64 {
    loop {
        if layer == 0 {
            return tail(rng, u < 0.0);
        }
        // In a wedge: under the curve between this layer's edges?
        let f_outer = (-0.5 * (EDGE[layer] * EDGE[layer] - x * x)).exp();
        let f_inner = (-0.5 * (EDGE[layer + 1] * EDGE[layer + 1] - x * x)).exp();
        if f_inner + rng.uniform() * (f_outer - f_inner) < 1.0 {
            return x;
        }
        (layer, u, x) = point(rng.next_u64());
        if x.abs() < EDGE[layer + 1] {
            return x;
        }
    }
}

/// A draw beyond `R` (Marsaglia, 1964), negative when `negative`.
fn tail(rng: &mut Rng, negative: bool) -> f64 {
    loop {
        // (0, 1]: the logarithms are finite.
        let x = (1.0 - rng.uniform()).ln() / TAIL_START;
        let y = (1.0 - rng.uniform()).ln();
        if -2.0 * y >= x * x {
            return if negative {
                x - TAIL_START
            } else {
                TAIL_START - x
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The standard normal distribution function, by Abramowitz and Stegun 7.1.26 (error
    /// below 1.5e-7, far under the test's tolerance).
    fn normal_cdf(x: f64) -> f64 {
        let z = x.abs() / std::f64::consts::SQRT_2;
        let t = 1.0 / (1.0 + 0.327_591_1 * z);
        let poly = t
            * (0.254_829_592
                + t * (-0.284_496_736
                    + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
        let erf = 1.0 - poly * (-z * z).exp();
        if x >= 0.0 {
            0.5 * (1.0 + erf)
        } else {
            0.5 * (1.0 - erf)
        }
    }

    fn density(x: f64) -> f64 {
        (-0.5 * x * x).exp()
    }

    #[test]
    fn the_edges_are_those_of_the_recursion() {
        let mut f = density(TAIL_START);
        assert!((EDGE[0] / (LAYER_AREA / f) - 1.0).abs() < 1e-14);
        assert_eq!(EDGE[1], TAIL_START);
        for i in 2..LAYERS {
            let x = (-2.0 * (LAYER_AREA / EDGE[i - 1] + f).ln()).sqrt();
            assert!(
                (EDGE[i] / x - 1.0).abs() < 1e-12,
                "edge {i}: {} against {x}",
                EDGE[i]
            );
            f = density(EDGE[i]);
        }
        assert_eq!(EDGE[LAYERS], 0.0);
    }

    #[test]
    fn the_layers_close_at_zero_with_the_area_they_were_built_for() {
        // The recursion's last layer is a cap of area V on top of the curve: the
        // constants are those of 256 layers.
        assert!(EDGE.windows(2).all(|w| w[0] > w[1]));
        let top = EDGE[LAYERS - 1] * (1.0 - density(EDGE[LAYERS - 1]));
        assert!(
            (top / LAYER_AREA - 1.0).abs() < 1e-6,
            "top layer {top} against {LAYER_AREA}"
        );
    }

    #[test]
    fn draws_follow_the_normal_distribution() {
        let mut rng = Rng::for_stream(11, 3);
        let n = 400_000;
        let mut xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let kurtosis = xs.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / n as f64 / var.powi(2);
        // Standard errors: 0.0016 for the mean, 0.0022 for the variance, 0.008 for kurtosis.
        assert!(mean.abs() < 0.008, "mean {mean}");
        assert!((var - 1.0).abs() < 0.011, "variance {var}");
        assert!((kurtosis - 3.0).abs() < 0.05, "kurtosis {kurtosis}");
        // Kolmogorov–Smirnov: the 0.1 % critical distance is 1.95/√n = 0.0031.
        xs.sort_by(f64::total_cmp);
        let d = xs
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let f = normal_cdf(*x);
                (f - i as f64 / n as f64)
                    .abs()
                    .max(((i + 1) as f64 / n as f64 - f).abs())
            })
            .fold(0.0, f64::max);
        assert!(d < 0.0031, "KS distance {d}");
    }

    #[test]
    fn consecutive_draws_are_uncorrelated() {
        let mut rng = Rng::for_stream(2, 8);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        // Lag 1 to 3 (a draw may take several 64-bit words); standard error 1/√n = 0.0022.
        for lag in 1..=3 {
            let r = xs.iter().zip(&xs[lag..]).map(|(a, b)| a * b).sum::<f64>() / n as f64;
            assert!(r.abs() < 0.01, "lag {lag}: {r}");
        }
        // And the square's: a layer chosen with a bias would show in how far draws reach.
        let r2 = xs
            .iter()
            .zip(&xs[1..])
            .map(|(a, b)| (a * a - 1.0) * (b * b - 1.0))
            .sum::<f64>()
            / n as f64;
        assert!(r2.abs() < 0.02, "{r2}");
    }

    #[test]
    fn the_tail_beyond_the_base_strip_is_drawn_as_often_as_it_should_be() {
        let mut rng = Rng::for_stream(5, 9);
        let n = 2_000_000;
        let (mut beyond, mut negative) = (0u32, 0u32);
        for _ in 0..n {
            let x = standard_normal(&mut rng);
            if x.abs() > TAIL_START {
                beyond += 1;
                negative += u32::from(x < 0.0);
            }
        }
        // P(|x| > 3.654) = 2.58e-4: 516 expected, standard deviation 23.
        let expected = 2.0 * (1.0 - normal_cdf(TAIL_START)) * n as f64;
        assert!(
            (f64::from(beyond) - expected).abs() < 5.0 * expected.sqrt(),
            "{beyond} against {expected}"
        );
        assert!(
            negative > beyond / 3 && negative < 2 * beyond / 3,
            "{negative} of {beyond}"
        );
    }
}
