//! The channel vocabulary of results: how a channel is named in `timeseries.csv` (its unit
//! in brackets after the name, `hull.z [m]`), so every reader finds name and unit in one place.

use tankdyn_core::Channel;

/// The CSV header cell of a channel: `name [unit]` (`name` alone when the unit is empty).
pub fn header(c: &Channel) -> String {
    if c.unit.is_empty() {
        c.name.clone()
    } else {
        format!("{} [{}]", c.name, c.unit)
    }
}

/// Name and unit of a CSV header cell written by [`header`] (or a plain name).
pub fn parse_header(cell: &str) -> (String, Option<String>) {
    let cell = cell.trim().trim_matches('"');
    match (cell.rfind('['), cell.ends_with(']')) {
        (Some(i), true) => (
            cell[..i].trim().to_string(),
            Some(cell[i + 1..cell.len() - 1].trim().to_string()),
        ),
        _ => (cell.to_string(), None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trip() {
        let c = Channel::new("hull.z_acc", "m/s^2", "");
        assert_eq!(header(&c), "hull.z_acc [m/s^2]");
        assert_eq!(
            parse_header(&header(&c)),
            ("hull.z_acc".to_string(), Some("m/s^2".to_string()))
        );
        assert_eq!(parse_header("time"), ("time".to_string(), None));
        let bare = Channel::new("count", "", "");
        assert_eq!(header(&bare), "count");
    }
}
