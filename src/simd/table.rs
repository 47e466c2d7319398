//! A lookup table in both precisions.

/// A lookup table in both precisions: scalar code and `f64` lanes read the `f64` values
/// (the table derefs to them), `f32` lanes gather from their own copy (one gather
/// instruction for all lanes).
#[derive(Clone, Debug)]
pub(crate) struct Table {
    f64: Vec<f64>,
    f32: Vec<f32>,
}

impl std::ops::Deref for Table {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.f64
    }
}

impl Table {
    /// The table of `values`.
    pub fn new(values: Vec<f64>) -> Self {
        Table {
            f32: values.iter().map(|&v| v as f32).collect(),
            f64: values,
        }
    }

    /// The values.
    #[inline(always)]
    pub fn f64s(&self) -> &[f64] {
        &self.f64
    }

    /// The values rounded to `f32`.
    #[inline(always)]
    pub fn f32s(&self) -> &[f32] {
        &self.f32
    }
}
