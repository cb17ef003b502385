//! Running mean and (co)variance with exact-order removal (Welford's update
//! and its inverse), shared by the log-normal and the bivariate Gaussian.

/// Running moments of `D`-dimensional observations: the count, the mean and
/// the matrix of summed cross-deviations `M2[i][j] = sum (x_i - m_i)(x_j - m_j)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Moments<const D: usize> {
    pub(crate) n: usize,
    pub(crate) mean: [f64; D],
    pub(crate) m2: [[f64; D]; D],
}

impl<const D: usize> Default for Moments<D> {
    fn default() -> Self {
        Self {
            n: 0,
            mean: [0.0; D],
            m2: [[0.0; D]; D],
        }
    }
}

impl<const D: usize> Moments<D> {
    pub(crate) fn add(&mut self, x: &[f64; D]) {
        self.n += 1;
        let n = self.n as f64;
        let mut before = [0.0; D];
        for i in 0..D {
            before[i] = x[i] - self.mean[i];
            self.mean[i] += before[i] / n;
        }
        for i in 0..D {
            for j in 0..D {
                self.m2[i][j] += before[i] * (x[j] - self.mean[j]);
            }
        }
    }

    /// Inverse of [`Moments::add`]; the caller checks `n > 0`.
    pub(crate) fn remove(&mut self, x: &[f64; D]) {
        if self.n <= 1 {
            *self = Self::default();
            return;
        }
        let n_after = (self.n - 1) as f64;
        let mut after = [0.0; D];
        let mut old_mean = self.mean;
        for i in 0..D {
            // mean_before = (n mean - x) / (n - 1) = mean - (x - mean) / (n - 1)
            old_mean[i] = self.mean[i] - (x[i] - self.mean[i]) / n_after;
            after[i] = x[i] - old_mean[i];
        }
        for i in 0..D {
            for j in 0..D {
                self.m2[i][j] -= after[i] * (x[j] - self.mean[j]);
            }
            self.m2[i][i] = self.m2[i][i].max(0.0);
        }
        self.mean = old_mean;
        self.n -= 1;
    }
}
