//! Least-squares line through the screen-coverage points (Figures 6–7).

use serde::Serialize;

/// y = slope·x + intercept, and how well it fits.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Line {
    pub slope: f64,
    pub intercept: f64,
    /// Coefficient of determination: 1 − SS_res / SS_tot (1 for points on a line).
    pub r2: f64,
}

impl Line {
    /// The ordinary least-squares line; fewer than two distinct x give slope 0 through the mean.
    pub fn least_squares(points: &[(f64, f64)]) -> Line {
        let n = points.len() as f64;
        if n == 0.0 {
            return Line::default();
        }
        let mean_x = points.iter().map(|p| p.0).sum::<f64>() / n;
        let mean_y = points.iter().map(|p| p.1).sum::<f64>() / n;
        let sxx: f64 = points.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
        let sxy: f64 = points.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
        let slope = if sxx > 0.0 { sxy / sxx } else { 0.0 };
        let intercept = mean_y - slope * mean_x;
        let ss_tot: f64 = points.iter().map(|p| (p.1 - mean_y).powi(2)).sum();
        let ss_res: f64 = points.iter().map(|p| (p.1 - slope * p.0 - intercept).powi(2)).sum();
        let r2 = if ss_tot > 0.0 { 1.0 - ss_res / ss_tot } else { 1.0 };
        Line { slope, intercept, r2 }
    }

    pub fn at(&self, x: f64) -> f64 {
        self.slope * x + self.intercept
    }
}

#[cfg(test)]
mod tests {
    use super::Line;

    #[test]
    fn points_on_a_line_fit_exactly() {
        let points: Vec<(f64, f64)> = (0..=32)
            .map(|k| (k as f64 * 3.125, 2.0 * k as f64 * 3.125 + 5.0))
            .collect();
        let line = Line::least_squares(&points);
        assert!((line.slope - 2.0).abs() < 1e-12 && (line.intercept - 5.0).abs() < 1e-9);
        assert!((line.r2 - 1.0).abs() < 1e-12);
        assert!((line.at(100.0) - 205.0).abs() < 1e-9);
    }

    #[test]
    fn known_fit_of_scattered_points() {
        // x = 0..4, y = 1, 3, 2, 5, 4: slope 0.8, intercept 1.4, R² = 6.4 / 10.
        let points = [(0.0, 1.0), (1.0, 3.0), (2.0, 2.0), (3.0, 5.0), (4.0, 4.0)];
        let line = Line::least_squares(&points);
        assert!((line.slope - 0.8).abs() < 1e-12, "{line:?}");
        assert!((line.intercept - 1.4).abs() < 1e-12, "{line:?}");
        assert!((line.r2 - 0.64).abs() < 1e-12, "{line:?}");
    }
}
