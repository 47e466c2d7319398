//! `.npy` arrays in and out (`npyz`): fields read as `f32` or `f64`, images written as
//! float64.

use spherical_traversal::Image;
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

/// A field's values as read, in their own precision.
pub enum Values {
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Values {
    /// The values as the library's field.
    pub fn as_field(&self) -> spherical_traversal::Field<'_> {
        match self {
            Values::F32(v) => spherical_traversal::Field::F32(v),
            Values::F64(v) => spherical_traversal::Field::F64(v),
        }
    }

    /// The values in `f64`.
    pub fn into_f64(self) -> Vec<f64> {
        match self {
            Values::F32(v) => v.into_iter().map(f64::from).collect(),
            Values::F64(v) => v,
        }
    }
}

/// The `.npy` array in `path`: f32 or f64, C order, of shape `shape`; or why not.
pub fn read_field(path: &Path, shape: [usize; 3]) -> Result<Values, String> {
    let name = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("{name}: {e}"))?;
    let npy = npyz::NpyFile::new(&bytes[..]).map_err(|e| format!("{name}: {e}"))?;
    let got: Vec<u64> = npy.shape().to_vec();
    if got != shape.map(|n| n as u64) {
        return Err(format!(
            "{name}: shape {got:?}, the grid's is {shape:?} ([n_radial, n_polar, n_azimuthal])"
        ));
    }
    if npy.order() != npyz::Order::C {
        return Err(format!("{name}: Fortran order; save it in C order"));
    }
    let size = match npy.dtype() {
        npyz::DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => t.size_field(),
        other => {
            return Err(format!(
                "{name}: dtype {}, expected float32 or float64",
                other.descr()
            ));
        }
    };
    let read = |e: std::io::Error| format!("{name}: {e}");
    match size {
        4 => Ok(Values::F32(npy.into_vec::<f32>().map_err(read)?)),
        8 => Ok(Values::F64(npy.into_vec::<f64>().map_err(read)?)),
        _ => Err(format!(
            "{name}: a {size}-byte float, expected float32 or float64"
        )),
    }
}

/// Writes `image` to `path` as a float64 `.npy` array of shape `[PY, PX]`, row 0 first.
pub fn write_image(path: &Path, image: &Image) -> Result<(), String> {
    use npyz::WriterBuilder;
    let name = path.display();
    let file = File::create(path).map_err(|e| format!("{name}: {e}"))?;
    let mut writer = npyz::WriteOptions::new()
        .default_dtype()
        .shape(&[image.height() as u64, image.width() as u64])
        .writer(BufWriter::new(file))
        .begin_nd()
        .map_err(|e| format!("{name}: {e}"))?;
    writer
        .extend(image.pixels().iter().copied())
        .map_err(|e| format!("{name}: {e}"))?;
    writer.finish().map_err(|e| format!("{name}: {e}"))
}
