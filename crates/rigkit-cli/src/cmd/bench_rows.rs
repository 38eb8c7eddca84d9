//! The rows `rigkit bench --json` prints: one figure of rigkit beside one anchor measured in the
//! same run, `{"name", "median", "best", "unit", "anchor", "anchor_median", "ratio"}`. A figure
//! without an anchor has `anchor`, `anchor_median` and `ratio` null: no ratio is ever made
//! from a stored figure.

use std::time::Duration;

use serde::Serialize;

/// One JSON row.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct JsonRow {
    /// What was measured, as the table names it.
    pub name: String,
    /// rigkit's figure at the median, in `unit`.
    pub median: f64,
    /// rigkit's figure at its best sample, in `unit`.
    pub best: f64,
    /// Unit of `median`, `best` and `anchor_median`.
    pub unit: String,
    /// The anchor measured in the same run (e.g. `ozz 0.16.0 sse2`, `scalar baseline`).
    pub anchor: Option<String>,
    /// The anchor's figure at its median, in `unit`.
    pub anchor_median: Option<f64>,
    /// The anchor's median time over rigkit's (> 1 = rigkit faster).
    pub ratio: Option<f64>,
}

/// A figure: call times turned into `unit` by `per_call`.
pub struct Figure {
    /// Row name.
    pub name: String,
    /// Unit of the figure.
    pub unit: String,
    /// Converts the time of one call into the figure.
    pub per_call: Box<dyn Fn(Duration) -> f64>,
}

impl Figure {
    /// The row of this figure for rigkit's `median` and `best` call times, beside `anchor`
    /// (its name and median call time) when there is one.
    pub fn row(
        &self,
        median: Duration,
        best: Duration,
        anchor: Option<(&str, Duration)>,
    ) -> JsonRow {
        JsonRow {
            name: self.name.clone(),
            median: (self.per_call)(median),
            best: (self.per_call)(best),
            unit: self.unit.clone(),
            anchor: anchor.map(|(a, _)| a.to_string()),
            anchor_median: anchor.map(|(_, t)| (self.per_call)(t)),
            ratio: anchor.map(|(_, t)| t.as_secs_f64() / median.as_secs_f64()),
        }
    }
}

/// Prints `rows` as one JSON array, a row per line.
pub fn print_json(rows: &[JsonRow]) -> Result<(), serde_json::Error> {
    let lines = rows
        .iter()
        .map(serde_json::to_string)
        .collect::<Result<Vec<_>, _>>()?;
    println!("[\n{}\n]", lines.join(",\n"));
    Ok(())
}

/// Median of `values` (the upper middle for an even count); `None` when empty.
pub fn median<T: Copy + PartialOrd>(values: &[T]) -> Option<T> {
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    v.get(v.len() / 2).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_is_the_anchor_time_over_rigkits_and_absent_without_anchor() {
        let fig = Figure {
            name: "fk".into(),
            unit: "ns/joint".into(),
            per_call: Box::new(|d| d.as_secs_f64() * 1e9 / 10.0),
        };
        let r = fig.row(Duration::from_nanos(100), Duration::from_nanos(90), None);
        assert_eq!((r.median, r.best), (10.0, 9.0));
        assert_eq!((r.anchor, r.anchor_median, r.ratio), (None, None, None));
        let r = fig.row(
            Duration::from_nanos(100),
            Duration::from_nanos(90),
            Some(("ozz", Duration::from_nanos(150))),
        );
        assert_eq!(r.anchor_median, Some(15.0));
        assert_eq!(r.ratio, Some(1.5));
        let json = serde_json::to_value(&r).unwrap();
        let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 7);
        assert_eq!(median(&[3, 1, 2]), Some(2));
    }
}
