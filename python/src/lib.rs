//! `spherical_traversal._native`: the library's grids, walks and projections for Python.
//! The package `spherical_traversal` wraps what is here (named tuples for the walks).
//!
//! Arrays come in through NumPy (any float dtype and memory order; copied only where the
//! library needs contiguous values), bad input raises `ValueError` with the library's
//! message, and the interpreter is released while rays are walked.

use glam::DVec3;
use numpy::ndarray::{Array2, ArrayView1, ArrayView2, CowArray, Dimension, ShapeBuilder};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayLike1,
    PyArrayLikeDyn, PyArrayMethods, PyReadonlyArray, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyInt, PyTuple};
use spherical_traversal as st;
use std::borrow::Cow;
use std::fmt::Display;

/// `ValueError` with `error`'s message.
fn value_error(error: impl Display) -> PyErr {
    PyValueError::new_err(error.to_string())
}

/// `array`'s elements: a view where NumPy aligned them for their type, else an aligned
/// copy. A Rust view of misaligned elements is undefined behaviour, and NumPy arrays can be
/// misaligned (arrays unpickled from a buffer, as Dask's workers receive them, or views of
/// bytes at an odd offset).
fn elements<'a, T, D>(array: &'a PyReadonlyArray<'_, T, D>) -> PyResult<CowArray<'a, T, D>>
where
    T: numpy::Element + Clone,
    D: Dimension,
{
    if array.is_aligned() {
        return Ok(CowArray::from(array.as_array()));
    }
    let copy = array
        .as_any()
        .call_method0("copy")?
        .cast_into::<PyArray<T, D>>()?;
    Ok(CowArray::from(copy.readonly().as_array().to_owned()))
}

/// A 3-vector argument called `name`.
fn vec3(name: &str, value: &PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<DVec3> {
    let v = elements(value)?;
    if v.len() != 3 {
        return Err(value_error(format!(
            "{name} must have 3 elements, got {}",
            v.len()
        )));
    }
    Ok(DVec3::new(v[0], v[1], v[2]))
}

/// The visits' `t_enter` and `t_exit` as NumPy arrays.
fn times<'py>(py: Python<'py>, visits: &[st::Visit]) -> [Bound<'py, PyArray1<f64>>; 2] {
    [
        visits.iter().map(|v| v.t_enter).collect::<Vec<_>>(),
        visits.iter().map(|v| v.t_exit).collect(),
    ]
    .map(|t| t.into_pyarray(py))
}

/// A batch's visits, kept in the library's layout for the NumPy arrays that view them.
#[pyclass(frozen)]
struct Visits(Vec<st::Visit>);

// The views below rely on this layout (`Visit` and `VoxelIndex` are `repr(C)`): the
// three `u32` of the index at bytes 0..12, `t_enter` at 16, `t_exit` at 24, 32 in all.
const _: () = {
    use std::mem::{offset_of, size_of};
    assert!(size_of::<st::Visit>() == 32 && size_of::<st::VoxelIndex>() == 12);
    assert!(offset_of!(st::Visit, index) == 0 && offset_of!(st::VoxelIndex, radial) == 0);
    assert!(offset_of!(st::VoxelIndex, polar) == 4 && offset_of!(st::VoxelIndex, azimuthal) == 8);
    assert!(offset_of!(st::Visit, t_enter) == 16 && offset_of!(st::Visit, t_exit) == 24);
};

/// `visits` as read-only NumPy arrays without a copy: the `(m, 3)` uint32 indices and the
/// `t_enter` and `t_exit` float64 arrays, strided views of one buffer that they keep alive.
fn visit_views<'py>(py: Python<'py>, visits: Vec<st::Visit>) -> PyResult<[Bound<'py, PyAny>; 3]> {
    let m = visits.len();
    let owner = Bound::new(py, Visits(visits))?;
    let base = owner.get().0.as_ptr();
    // Strides in elements: a visit is 8 u32s or 4 f64s.
    let (index_shape, time_shape) = ((m, 3).strides((8, 1)), (m,).strides((4,)));
    // SAFETY: `base` points to `m` initialised visits (a dangling, aligned pointer when
    // `m == 0`, read by no view), laid out as the assertions above check, so each view
    // reads only index and time fields, aligned, within the buffer. The buffer lives in
    // `owner`, which every array keeps as its base object and which never changes or
    // reallocates it (it is frozen and has no methods); the arrays are made read-only, and
    // NumPy cannot make them writeable again because they do not own their data.
    let arrays = unsafe {
        let index = ArrayView2::from_shape_ptr(index_shape, base.cast::<u32>());
        let times = base.cast::<f64>();
        let t_enter = ArrayView1::from_shape_ptr(time_shape, times.add(2));
        let t_exit = ArrayView1::from_shape_ptr(time_shape, times.add(3));
        (
            PyArray2::borrow_from_array(&index, owner.clone().into_any()),
            PyArray1::borrow_from_array(&t_enter, owner.clone().into_any()),
            PyArray1::borrow_from_array(&t_exit, owner.into_any()),
        )
    };
    // One array at a time (they overlap, so NumPy's borrow checking allows one writer),
    // each borrow ending as soon as its array is read-only.
    let (index, t_enter, t_exit) = arrays;
    let index = index.try_readwrite()?.make_nonwriteable().as_any().clone();
    let t_enter = t_enter
        .try_readwrite()?
        .make_nonwriteable()
        .as_any()
        .clone();
    let t_exit = t_exit.try_readwrite()?.make_nonwriteable().as_any().clone();
    Ok([index, t_enter, t_exit])
}

/// `rows` of three as an `(m, 3)` array.
fn rows<'py, T: numpy::Element>(py: Python<'py>, rows: Vec<[T; 3]>) -> Bound<'py, PyArray2<T>> {
    let m = rows.len();
    let flat: Vec<T> = rows.into_iter().flatten().collect();
    Array2::from_shape_vec((m, 3), flat)
        .expect("m rows of three values")
        .into_pyarray(py)
}

/// The seed document's traversal (its Cython `walk_spherical_volume`): the voxels the
/// ray `ray_origin + t * ray_direction`, `t` in `[t_begin, t_end]`, passes through, as an
/// `(N, 3)` int64 array of `[radial, polar, azimuthal]` in the seed's numbering (radial 1
/// is the outermost shell). With `return_times=True`, also the `t_enter` and `t_exit`
/// arrays of the visits. A ray lying in an angular boundary belongs to the bin below it,
/// as in the seed (`boundary_tie="below"`; `"above"` for the half-open rule).
#[pyfunction]
#[pyo3(signature = (
    ray_origin, ray_direction, min_bound, max_bound, num_radial_sections,
    num_polar_sections, num_azimuthal_sections, sphere_center, t_begin, t_end,
    return_times = false, boundary_tie = "below",
))]
#[allow(clippy::too_many_arguments)]
fn walk_spherical_volume<'py>(
    py: Python<'py>,
    ray_origin: PyArrayLike1<'py, f64, AllowTypeChange>,
    ray_direction: PyArrayLike1<'py, f64, AllowTypeChange>,
    min_bound: PyArrayLike1<'py, f64, AllowTypeChange>,
    max_bound: PyArrayLike1<'py, f64, AllowTypeChange>,
    num_radial_sections: usize,
    num_polar_sections: usize,
    num_azimuthal_sections: usize,
    sphere_center: PyArrayLike1<'py, f64, AllowTypeChange>,
    t_begin: f64,
    t_end: f64,
    return_times: bool,
    boundary_tie: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let tie = self::boundary_tie(boundary_tie)?;
    let grid = st::seed_grid(
        vec3("min_bound", &min_bound)?.to_array(),
        vec3("max_bound", &max_bound)?.to_array(),
        [
            num_radial_sections,
            num_polar_sections,
            num_azimuthal_sections,
        ],
        vec3("sphere_center", &sphere_center)?.to_array(),
    )
    .map_err(|e| value_error(st::SeedError::Grid(e)))?
    .with_boundary_tie(tie);
    let ray = st::Ray::with_range(
        vec3("ray_origin", &ray_origin)?,
        vec3("ray_direction", &ray_direction)?,
        t_begin,
        t_end,
    );
    let visits = grid
        .walk_vec(&ray)
        .map_err(|e| value_error(st::SeedError::Walk(e)))?;
    let n = grid.radial_bins();
    let voxels = rows(
        py,
        visits
            .iter()
            .map(|v| v.index.to_seed(n).map(i64::from))
            .collect(),
    );
    if return_times {
        let [t_enter, t_exit] = times(py, &visits);
        Ok(PyTuple::new(
            py,
            [voxels.into_any(), t_enter.into_any(), t_exit.into_any()],
        )?
        .into_any())
    } else {
        Ok(voxels.into_any())
    }
}

/// One axis's edges from Python: a tuple `(lo, hi, n)` with an int `n` (uniform bins) or
/// a sequence of edges.
fn edges(name: &str, axis: &Bound<'_, PyAny>) -> PyResult<st::Edges> {
    if let Ok(t) = axis.cast::<PyTuple>()
        && t.len() == 3
        && t.get_item(2)?.is_instance_of::<PyInt>()
    {
        let (lo, hi, n): (f64, f64, usize) = t.extract().map_err(|_| {
            value_error(format!(
                "{name}: (lo, hi, n) needs two numbers and an n >= 0"
            ))
        })?;
        return Ok(st::Edges::uniform(lo, hi, n));
    }
    let e: PyArrayLike1<'_, f64, AllowTypeChange> = axis.extract().map_err(|_| {
        value_error(format!(
            "{name} must be a 1-D sequence of edges or a tuple (lo, hi, n)"
        ))
    })?;
    Ok(st::Edges::explicit(elements(&e)?.to_vec()))
}

/// `edges` as Python gave them: `(lo, hi, n)` or a list of edges.
fn edges_to_python<'py>(py: Python<'py>, edges: &Option<st::Edges>) -> PyResult<Bound<'py, PyAny>> {
    Ok(match edges {
        None => py.None().into_bound(py),
        Some(st::Edges::Uniform { lo, hi, n }) => (*lo, *hi, *n).into_pyobject(py)?.into_any(),
        Some(st::Edges::LogSpaced { .. }) => unreachable!("Python grids have no log-spaced axes"),
        Some(st::Edges::Explicit(e)) => e.clone().into_pyarray(py).into_any(),
    })
}

/// A spherical grid: `radial` shells x `polar` sections x `azimuthal` sections around
/// `center`.
///
/// Each axis is an array of strictly increasing edges or a tuple `(lo, hi, n)` of `n`
/// uniform bins; `polar` and `azimuthal` default to one bin over their whole range.
/// `convention` is `"physics"` (polar theta from +z in [0, pi], azimuthal phi from +x
/// around +z) or `"seed"` (the seed document's angles). `boundary_tie`: the bin of a ray
/// lying in an angular boundary, `"above"` it (the half-open rule) or `"below"` (the
/// seed's). Grids pickle.
#[pyclass(
    name = "SphericalGrid",
    module = "spherical_traversal._native",
    frozen,
    subclass
)]
struct Grid {
    grid: st::SphericalGrid,
    /// The axes as given, for pickling.
    axes: [Option<st::Edges>; 3],
}

/// The convention called `name`.
fn convention(name: &str) -> PyResult<st::Convention> {
    match name {
        "physics" => Ok(st::Convention::Physics),
        "seed" => Ok(st::Convention::Seed),
        _ => Err(value_error(format!(
            "unknown convention {name:?}: expected \"physics\" or \"seed\""
        ))),
    }
}

/// The boundary tie rule called `name`.
fn boundary_tie(name: &str) -> PyResult<st::BoundaryTie> {
    name.parse().map_err(value_error)
}

/// The kernel called `name`.
fn kernel(name: &str) -> PyResult<st::Kernel> {
    name.parse().map_err(value_error)
}

/// Rays for a batch: `origins` and `directions` `(n, 3)` (either may be one `(3,)`
/// vector for all), `t_begin` and `t_end` numbers or `(n,)` arrays.
fn rays(
    origins: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    directions: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    t_begin: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
    t_end: &PyArrayLikeDyn<'_, f64, AllowTypeChange>,
) -> PyResult<Vec<st::Ray>> {
    let (o, d) = (elements(origins)?, elements(directions)?);
    let (tb, te) = (elements(t_begin)?, elements(t_end)?);
    let (o, d, tb, te) = (o.view(), d.view(), tb.view(), te.view());
    let vectors =
        |name: &str, a: &numpy::ndarray::ArrayViewD<'_, f64>| -> PyResult<Option<usize>> {
            match a.shape() {
                [3] => Ok(None),
                [n, 3] => Ok(Some(*n)),
                s => Err(value_error(format!(
                    "{name} must have shape (n, 3) or (3,), got {s:?}"
                ))),
            }
        };
    let scalars =
        |name: &str, a: &numpy::ndarray::ArrayViewD<'_, f64>| -> PyResult<Option<usize>> {
            match a.shape() {
                [] => Ok(None),
                [n] => Ok(Some(*n)),
                s => Err(value_error(format!(
                    "{name} must be a number or have shape (n,), got {s:?}"
                ))),
            }
        };
    let counts = [
        ("origins", vectors("origins", &o)?),
        ("directions", vectors("directions", &d)?),
        ("t_begin", scalars("t_begin", &tb)?),
        ("t_end", scalars("t_end", &te)?),
    ];
    let n = counts.iter().find_map(|c| c.1).unwrap_or(1);
    if let Some((name, Some(m))) = counts.iter().find(|c| c.1.is_some_and(|m| m != n)) {
        return Err(value_error(format!(
            "{name} has {m} rays, {} has {n}",
            counts.iter().find(|c| c.1 == Some(n)).map_or("", |c| c.0)
        )));
    }
    let vector = |a: &numpy::ndarray::ArrayViewD<'_, f64>, i: usize| {
        if a.ndim() == 1 {
            DVec3::new(a[[0]], a[[1]], a[[2]])
        } else {
            DVec3::new(a[[i, 0]], a[[i, 1]], a[[i, 2]])
        }
    };
    let scalar = |a: &numpy::ndarray::ArrayViewD<'_, f64>, i: usize| {
        if a.ndim() == 0 { a[[]] } else { a[[i]] }
    };
    Ok((0..n)
        .map(|i| st::Ray::with_range(vector(&o, i), vector(&d, i), scalar(&tb, i), scalar(&te, i)))
        .collect())
}

/// A field's values in C order: borrowed where NumPy holds them that way, else copied.
enum Values<'a> {
    F32(Cow<'a, [f32]>),
    F64(Cow<'a, [f64]>),
}

impl Values<'_> {
    /// The values as the library's field.
    fn as_field(&self) -> st::Field<'_> {
        match self {
            Values::F32(c) => st::Field::F32(c),
            Values::F64(c) => st::Field::F64(c),
        }
    }
}

/// A field array as NumPy gave it: `float32` kept, every other dtype as `float64`.
enum Field<'py> {
    F32(PyReadonlyArrayDyn<'py, f32>),
    F64(PyArrayLikeDyn<'py, f64, AllowTypeChange>),
}

impl<'py> Field<'py> {
    /// `array` (called `name`), checked to have `grid`'s shape.
    fn new(name: &str, array: &Bound<'py, PyAny>, grid: &st::SphericalGrid) -> PyResult<Self> {
        let field = if let Ok(a) = array.cast::<PyArrayDyn<f32>>() {
            Field::F32(a.readonly())
        } else {
            Field::F64(
                array
                    .extract()
                    .map_err(|_| value_error(format!("{name} must be an array of numbers")))?,
            )
        };
        let shape = match &field {
            Field::F32(a) => a.shape().to_vec(),
            Field::F64(a) => a.shape().to_vec(),
        };
        if shape != grid.shape() {
            let tuple = |s: &[usize]| {
                let parts: Vec<String> = s.iter().map(usize::to_string).collect();
                format!("({})", parts.join(", "))
            };
            return Err(value_error(format!(
                "{name} has shape {}, the grid's is {} (radial, polar, azimuthal)",
                tuple(&shape),
                tuple(&grid.shape())
            )));
        }
        Ok(field)
    }

    /// The values in C order.
    fn values(&self) -> PyResult<Values<'_>> {
        fn c_order<'a, T: numpy::Element + Copy>(
            a: &'a PyReadonlyArrayDyn<'_, T>,
        ) -> PyResult<Cow<'a, [T]>> {
            Ok(match a.as_slice() {
                // as_slice checks the alignment too.
                Ok(s) if a.is_c_contiguous() => Cow::Borrowed(s),
                _ => Cow::Owned(elements(a)?.iter().copied().collect()),
            })
        }
        Ok(match self {
            Field::F32(a) => Values::F32(c_order(a)?),
            Field::F64(a) => Values::F64(c_order(a)?),
        })
    }
}

/// Renders `integrator` through `projection` with the interpreter released.
fn render(
    py: Python<'_>,
    projection: &st::Projection<'_>,
    integrator: &st::BuiltinIntegrator<'_>,
) -> PyResult<Vec<f64>> {
    py.detach(|| projection.render_builtin(integrator))
        .map(st::Image::into_pixels)
        .map_err(value_error)
}

#[pymethods]
impl Grid {
    #[new]
    #[pyo3(signature = (
        radial, polar = None, azimuthal = None, center = None, convention = "physics",
        boundary_tie = "above",
    ))]
    fn new(
        radial: &Bound<'_, PyAny>,
        polar: Option<&Bound<'_, PyAny>>,
        azimuthal: Option<&Bound<'_, PyAny>>,
        center: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
        convention: &str,
        boundary_tie: &str,
    ) -> PyResult<Self> {
        let axes = [
            Some(edges("radial", radial)?),
            polar.map(|p| edges("polar", p)).transpose()?,
            azimuthal.map(|a| edges("azimuthal", a)).transpose()?,
        ];
        let mut builder = st::SphericalGrid::builder(self::convention(convention)?)
            .boundary_tie(self::boundary_tie(boundary_tie)?);
        if let Some(c) = &center {
            builder = builder.center(vec3("center", c)?);
        }
        let [r, p, a] = axes.clone();
        builder = builder.radial(r.expect("radial is given"));
        if let Some(p) = p {
            builder = builder.polar(p);
        }
        if let Some(a) = a {
            builder = builder.azimuthal(a);
        }
        let grid = builder.build().map_err(value_error)?;
        Ok(Grid { grid, axes })
    }

    /// Bins per axis, `(n_radial, n_polar, n_azimuthal)`: the shape of a field.
    #[getter]
    fn shape(&self) -> (usize, usize, usize) {
        let [r, p, a] = self.grid.shape();
        (r, p, a)
    }

    /// `"physics"` or `"seed"`.
    #[getter]
    fn convention(&self) -> &'static str {
        match self.grid.convention() {
            st::Convention::Physics => "physics",
            st::Convention::Seed => "seed",
        }
    }

    /// `"above"` or `"below"`: the bin of a ray lying in an angular boundary.
    #[getter]
    fn boundary_tie(&self) -> &'static str {
        self.grid.boundary_tie().name()
    }

    /// The centre `(x, y, z)`.
    #[getter]
    fn center(&self) -> (f64, f64, f64) {
        self.grid.center().into()
    }

    /// The radial edges.
    #[getter]
    fn radial_edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.grid.radial_edges().to_vec().into_pyarray(py)
    }

    /// The polar edges (radians).
    #[getter]
    fn polar_edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.grid.polar_edges().to_vec().into_pyarray(py)
    }

    /// The azimuthal edges (radians).
    #[getter]
    fn azimuthal_edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.grid.azimuthal_edges().to_vec().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        let (r, p, a) = self.shape();
        format!(
            "SphericalGrid(shape=({r}, {p}, {a}), convention={:?}, center={:?}, r_max={})",
            self.convention(),
            self.center(),
            self.grid.r_max()
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let [r, p, a] = &me.axes;
        let args = PyTuple::new(
            py,
            [
                edges_to_python(py, r)?,
                edges_to_python(py, p)?,
                edges_to_python(py, a)?,
                me.center().into_pyobject(py)?.into_any(),
                me.convention().into_pyobject(py)?.into_any(),
                me.boundary_tie().into_pyobject(py)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [slf.get_type().into_any(), args.into_any()])
    }

    /// The voxels of one ray `origin + t * direction`, `t` in `[t_begin, t_end]`, in
    /// order: `(index, t_enter, t_exit)`, `index` an `(m, 3)` uint32 array of
    /// `(radial, polar, azimuthal)` bins (0 is the innermost shell). Every argument is
    /// required: the defaults are the package's (`SphericalGrid.walk`).
    #[pyo3(signature = (origin, direction, t_begin, t_end))]
    fn walk<'py>(
        &self,
        py: Python<'py>,
        origin: PyArrayLike1<'py, f64, AllowTypeChange>,
        direction: PyArrayLike1<'py, f64, AllowTypeChange>,
        t_begin: f64,
        t_end: f64,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let ray = st::Ray::with_range(
            vec3("origin", &origin)?,
            vec3("direction", &direction)?,
            t_begin,
            t_end,
        );
        let visits = self.grid.walk_vec(&ray).map_err(value_error)?;
        let index = rows(py, visits.iter().map(|v| v.index.to_array()).collect());
        let [t_enter, t_exit] = times(py, &visits);
        PyTuple::new(
            py,
            [index.into_any(), t_enter.into_any(), t_exit.into_any()],
        )
    }

    /// Many rays at once, on `threads` threads (None: all cores), with `kernel`:
    /// `(indptr, index, t_enter, t_exit, errors)`, ray `i`'s visits at
    /// `indptr[i]:indptr[i + 1]`, `errors` a list of `(ray, message)` for invalid rays.
    /// Every argument is required: the defaults are the package's.
    #[pyo3(signature = (origins, directions, t_begin, t_end, kernel, threads))]
    #[allow(clippy::too_many_arguments)]
    fn walk_many<'py>(
        &self,
        py: Python<'py>,
        origins: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        directions: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        t_begin: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        t_end: PyArrayLikeDyn<'py, f64, AllowTypeChange>,
        kernel: &str,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let rays = rays(&origins, &directions, &t_begin, &t_end)?;
        let batch = self
            .grid
            .batch()
            .kernel(self::kernel(kernel)?)
            .threads(threads.unwrap_or(0));
        let csr = py.detach(|| batch.walk_csr(&rays[..]));
        let indptr: Vec<i64> = csr.offsets.iter().map(|&o| o as i64).collect();
        let [index, t_enter, t_exit] = visit_views(py, csr.visits)?;
        let errors: Vec<(usize, String)> = csr
            .errors
            .iter()
            .map(|(i, e)| (*i, e.to_string()))
            .collect();
        PyTuple::new(
            py,
            [
                indptr.into_pyarray(py).into_any(),
                index,
                t_enter,
                t_exit,
                errors.into_pyobject(py)?.into_any(),
            ],
        )
    }

    /// A projection of `field` (shape `grid.shape`): orthographic along `view` (None:
    /// `(0, 0, 1)`), or pinhole from `eye` towards `look_at` with a vertical field of view
    /// `fov_y` (radians); a `(PY, PX)` float64 array, row 0 at the top, `size = (PX, PY)`;
    /// with `window = ((row_start, row_stop), (col_start, col_stop))` only those pixels of
    /// it; `stop_below` stops emission-absorption lines below that transmittance. Every
    /// argument is required: the defaults and the documentation are the package's
    /// (`SphericalGrid.project`).
    #[pyo3(signature = (
        field, view, up, look_at, extent, size, integrator, absorption, kernel, threads,
        window, stop_below, eye, fov_y,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn project<'py>(
        &self,
        py: Python<'py>,
        field: &Bound<'py, PyAny>,
        view: Option<PyArrayLike1<'py, f64, AllowTypeChange>>,
        up: Option<PyArrayLike1<'py, f64, AllowTypeChange>>,
        look_at: Option<PyArrayLike1<'py, f64, AllowTypeChange>>,
        extent: Option<&Bound<'py, PyAny>>,
        size: (usize, usize),
        integrator: &str,
        absorption: Option<&Bound<'py, PyAny>>,
        kernel: &str,
        threads: Option<usize>,
        window: Option<((usize, usize), (usize, usize))>,
        stop_below: f64,
        eye: Option<PyArrayLike1<'py, f64, AllowTypeChange>>,
        fov_y: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let builtin: st::Builtin = integrator.parse().map_err(value_error)?;
        if stop_below != 0.0 && integrator != "emission-absorption" {
            return Err(value_error(format!(
                "stop_below is only for emission-absorption, not {integrator:?}"
            )));
        }
        let look_at = look_at.as_ref().map(|p| vec3("look_at", p)).transpose()?;
        let extent = extent
            .map(|e| match e.extract::<f64>() {
                Ok(side) => Ok((side, side)),
                Err(_) => e
                    .extract::<(f64, f64)>()
                    .map_err(|_| value_error("extent must be a number or (width, height)")),
            })
            .transpose()?;
        let camera = st::CameraParts {
            view: view.as_ref().map(|v| vec3("view", v)).transpose()?,
            eye: eye.as_ref().map(|p| vec3("eye", p)).transpose()?,
            look_at,
            extent,
            fov_y,
            up: up.as_ref().map(|u| vec3("up", u)).transpose()?,
            size: Some(size),
        }
        .camera(&self.grid)
        .map_err(value_error)?;
        let mut projection = self
            .grid
            .projection(camera)
            .kernel(self::kernel(kernel)?)
            .threads(threads.unwrap_or(0));
        let (rows, cols) = match window {
            Some(((r0, r1), (c0, c1))) => {
                projection = projection.window(r0..r1, c0..c1);
                (r1.saturating_sub(r0), c1.saturating_sub(c0))
            }
            None => (size.1, size.0),
        };
        let field = Field::new("field", field, &self.grid)?;
        let absorption = match (integrator, absorption) {
            ("emission-absorption", Some(k)) => Some(Field::new("absorption", k, &self.grid)?),
            ("emission-absorption", None) => {
                return Err(value_error("emission-absorption needs an absorption field"));
            }
            (_, Some(_)) => {
                return Err(value_error(format!(
                    "absorption is only for emission-absorption, not {integrator:?}"
                )));
            }
            (_, None) => None,
        };
        let values = field.values()?;
        let absorption = absorption.as_ref().map(Field::values).transpose()?;
        let mut chosen = builtin.over(values.as_field()).stop_below(stop_below);
        if let Some(k) = &absorption {
            chosen = chosen.absorption(k.as_field());
        }
        let pixels = render(py, &projection, &chosen)?;
        Ok(Array2::from_shape_vec((rows, cols), pixels)
            .expect("one value per pixel")
            .into_pyarray(py))
    }
}

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(walk_spherical_volume, m)?)?;
    m.add_class::<Grid>()?;
    m.add(
        "KERNELS",
        st::Kernel::ALL.iter().map(|k| k.name()).collect::<Vec<_>>(),
    )?;
    m.add(
        "INTEGRATORS",
        st::Builtin::ALL
            .iter()
            .map(|b| b.name())
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}
