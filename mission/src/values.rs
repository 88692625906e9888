//! QSettings value forms: numbers, booleans, `@Point(x y)`, `@Size(w h)`, point lists.

/// A finite number.
pub fn number(v: &str) -> Option<f64> {
    v.trim().parse::<f64>().ok().filter(|x| x.is_finite())
}

/// A non-negative integer that fits `u64`.
pub fn unsigned(v: &str) -> Option<u64> {
    v.trim().parse::<u64>().ok()
}

/// `true` or `false` (QSettings writes these; case is ignored).
pub fn boolean(v: &str) -> Option<bool> {
    match v.trim().to_ascii_lowercase().as_str() {
        "true" => Some(true),
        "false" => Some(false),
        _ => None,
    }
}

fn pair(v: &str, names: &[&str]) -> Option<[f64; 2]> {
    let v = v.trim();
    let inner = names.iter().find_map(|name| {
        v.strip_prefix('@')
            .and_then(|rest| rest.strip_prefix(name))
            .and_then(|rest| rest.strip_prefix('('))
            .and_then(|rest| rest.strip_suffix(')'))
    })?;
    let numbers: Vec<f64> = inner
        .split_whitespace()
        .map(number)
        .collect::<Option<Vec<f64>>>()?;
    match numbers.as_slice() {
        [a, b] => Some([*a, *b]),
        _ => None,
    }
}

/// `@Point(x y)` or `@PointF(x y)`.
pub fn point(v: &str) -> Option<[f64; 2]> {
    pair(v, &["PointF", "Point"])
}

/// `@Size(w h)` or `@SizeF(w h)`.
pub fn size(v: &str) -> Option<[f64; 2]> {
    pair(v, &["SizeF", "Size"])
}

/// `x y z, x y z, ...`: one or more points (QSettings writes a string list with commas).
pub fn points3(v: &str) -> Option<Vec<[f64; 3]>> {
    let points: Vec<[f64; 3]> = v
        .split(',')
        .map(|p| {
            let xs: Vec<f64> = p
                .split_whitespace()
                .map(number)
                .collect::<Option<Vec<f64>>>()?;
            match xs.as_slice() {
                [x, y, z] => Some([*x, *y, *z]),
                _ => None,
            }
        })
        .collect::<Option<Vec<_>>>()?;
    (!points.is_empty()).then_some(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qt_geometry_values() {
        assert_eq!(point("@Point(0 0)"), Some([0.0, 0.0]));
        assert_eq!(point("@PointF(2.5 -1)"), Some([2.5, -1.0]));
        assert_eq!(size("@Size(80 100)"), Some([80.0, 100.0]));
        for bad in [
            "@Point(0,0)",
            "@Point(0)",
            "@Point(0 0 0)",
            "Point(0 0)",
            "@Point(a b)",
            "@Point(0 0",
        ] {
            assert_eq!(point(bad), None, "{bad}");
        }
        assert_eq!(point("@Size(1 2)"), None);
    }

    #[test]
    fn scalars() {
        assert_eq!(number(" 2.5 "), Some(2.5));
        assert_eq!(number("inf"), None);
        assert_eq!(number("abc"), None);
        assert_eq!(unsigned("42"), Some(42));
        assert_eq!(unsigned("-1"), None);
        assert_eq!(boolean("True"), Some(true));
        assert_eq!(boolean("yes"), None);
    }

    #[test]
    fn point_lists() {
        assert_eq!(
            points3("0 0 1, 2 0 1"),
            Some(vec![[0.0, 0.0, 1.0], [2.0, 0.0, 1.0]])
        );
        assert_eq!(points3("0 0"), None);
        assert_eq!(points3(""), None);
        assert_eq!(points3("1 2 3,"), None);
    }
}
