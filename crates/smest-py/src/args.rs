//! The typed argument layer: `FromPyObject` newtypes for the arguments of every binding.
//!
//! Arrays: pyo3 does not tell `extract` which argument it converts, and the messages must name
//! it. So each array newtype converts in `extract` (`numpy.asarray(obj, dtype=float64)`: lists,
//! tuples, ints and other dtypes are accepted) and checks shape and finiteness in `get(what,
//! ...)`, where the name and the expected size are known. Every failure is a [`ShapeError`]
//! (wrong shape, length or type), a [`NonFiniteError`] (NaN / inf) or, for a value outside its
//! domain (a negative or fractional id), an [`InvalidInputError`]; each message starts with
//! the argument's name.
//!
//! Options (`shape`, `refine`, `method`, `state`, `model`, `matching`): enums whose argument
//! name is fixed, parsed in `extract`; an unknown string is a [`ShapeError`] naming the
//! argument and the accepted strings.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict};
use smest_core::fusion::FusionMethod;
use smest_core::localization::RefineMode;
use smest_core::nalgebra::{DMatrix, DVector, Vector2};
use smest_core::ttc::kalman::CovarianceMatching;
use smest_core::ttc::StateLayout;
use smest_core::Shape;

use crate::exceptions::{InvalidInputError, NonFiniteError, ShapeError};

static ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// Why an argument is not a float array.
#[derive(Clone, Copy)]
enum Refused {
    None,
    NotNumeric,
}

/// An argument as a float64 numpy array, or why it is not one (reported by name on use).
struct Floats<'py> {
    py: Python<'py>,
    array: Result<Bound<'py, PyArrayDyn<f64>>, Refused>,
}

impl<'py> Floats<'py> {
    fn convert(obj: &Bound<'py, PyAny>) -> Self {
        let py = obj.py();
        let array = |array| Floats { py, array };
        if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
            return array(Ok(a.clone()));
        }
        if obj.is_none() {
            return array(Err(Refused::None));
        }
        let converted = ASARRAY.import(py, "numpy", "asarray").and_then(|f| {
            let kwargs = PyDict::new(py);
            kwargs.set_item("dtype", "float64")?;
            f.call((obj,), Some(&kwargs))
        });
        match converted.map(|a| a.cast_into::<PyArrayDyn<f64>>()) {
            Ok(Ok(a)) => array(Ok(a)),
            _ => array(Err(Refused::NotNumeric)),
        }
    }

    /// The array, or the named error of its conversion.
    fn array(&self, what: &str) -> PyResult<&Bound<'py, PyArrayDyn<f64>>> {
        match &self.array {
            Ok(a) => Ok(a),
            Err(Refused::None) => {
                Err(self.shape_error(format!("{what}: expected an array of numbers, got None")))
            }
            Err(Refused::NotNumeric) => {
                Err(self.shape_error(format!("{what}: expected an array of numbers")))
            }
        }
    }

    fn shape_error(&self, message: String) -> PyErr {
        ShapeError::new_err(self.py, message)
    }

    /// Shape and row-major values (any strides), finiteness not checked.
    fn raw(&self, what: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
        let a = self.array(what)?;
        let ro = a.readonly();
        // One copy of a C-contiguous array (row-major, the order of `iter`); elementwise
        // otherwise (strided or Fortran order).
        let values = match ro.as_slice() {
            Ok(s) if a.is_c_contiguous() => s.to_vec(),
            _ => ro.as_array().iter().cloned().collect(),
        };
        Ok((a.shape().to_vec(), values))
    }

    /// Shape and row-major values, all finite.
    fn finite(&self, what: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
        let (shape, values) = self.raw(what)?;
        check_finite(self.py, &values, what)?;
        Ok((shape, values))
    }

    /// A 0-D or 1-D array as finite values.
    fn flat(&self, what: &str) -> PyResult<(bool, Vec<f64>)> {
        let (shape, values) = self.raw(what)?;
        if shape.len() > 1 {
            return Err(self.shape_error(format!(
                "{what}: expected a 1-D array, got {}-D",
                shape.len()
            )));
        }
        check_finite(self.py, &values, what)?;
        Ok((shape.is_empty(), values))
    }
}

fn check_finite(py: Python<'_>, values: &[f64], what: &str) -> PyResult<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(NonFiniteError::new_err(
            py,
            format!("{what} contains NaN or infinity"),
        ))
    }
}

impl Floats<'_> {
    fn length_error(&self, what: &str, expected: usize, got: usize) -> PyErr {
        self.shape_error(format!("{what}: expected length {expected}, got {got}"))
    }
}

/// The `FromPyObject` of an array newtype (conversion only; checks happen in `get`).
macro_rules! array_arg {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        pub struct $name<'py>(Floats<'py>);

        impl<'a, 'py> FromPyObject<'a, 'py> for $name<'py> {
            type Error = PyErr;
            fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
                Ok($name(Floats::convert(&obj)))
            }
        }

        impl<'py> $name<'py> {
            /// The interpreter the argument lives in.
            #[allow(dead_code)]
            pub fn py(&self) -> Python<'py> {
                self.0.py
            }
        }
    };
}

array_arg!(
    /// A 1-D float vector (a scalar is a length-1 vector).
    Vector
);
array_arg!(
    /// A 2-D float matrix.
    Matrix
);
array_arg!(
    /// One point (n,) or k points (k, n).
    Points
);
array_arg!(
    /// A list of k planar points, shape (k, 2).
    PointList
);
array_arg!(
    /// One value per item, or a scalar broadcast to every item.
    PerItem
);
array_arg!(
    /// One pair per item (k, 2), or a pair (2,) or a scalar broadcast to every item.
    PerItemPair
);
array_arg!(
    /// Non-negative integer ids (any integer-valued numeric array, or a scalar).
    Ids
);
array_arg!(
    /// An array of a fixed number of dimensions, NaN and inf allowed (map bounds, where NaN
    /// means "no information").
    Array
);

impl Vector<'_> {
    /// The vector; its length is checked when `len` is given.
    pub fn get(&self, what: &str, len: Option<usize>) -> PyResult<DVector<f64>> {
        let (_, v) = self.0.flat(what)?;
        match len {
            Some(n) if v.len() != n => Err(self.0.length_error(what, n, v.len())),
            _ => Ok(DVector::from_vec(v)),
        }
    }
}

impl Matrix<'_> {
    /// The matrix; `rows` / `cols` are checked when given.
    pub fn get(
        &self,
        what: &str,
        rows: Option<usize>,
        cols: Option<usize>,
    ) -> PyResult<DMatrix<f64>> {
        matrix(&self.0, what, rows, cols)
    }
}

fn matrix(
    f: &Floats<'_>,
    what: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<DMatrix<f64>> {
    let (shape, v) = f.raw(what)?;
    if shape.len() != 2 {
        return Err(f.shape_error(format!(
            "{what}: expected a 2-D array, got {}-D",
            shape.len()
        )));
    }
    let (r, c) = (shape[0], shape[1]);
    if !(rows.is_none_or(|x| x == r) && cols.is_none_or(|x| x == c)) {
        let fmt = |x: Option<usize>| x.map_or("any".to_string(), |v| v.to_string());
        return Err(f.shape_error(format!(
            "{what}: expected shape ({}, {}), got ({r}, {c})",
            fmt(rows),
            fmt(cols)
        )));
    }
    check_finite(f.py, &v, what)?;
    Ok(DMatrix::from_row_slice(r, c, &v))
}

impl Points<'_> {
    /// The points of dimension `n`, and whether a single point (1-D) was given.
    pub fn get(&self, what: &str, n: usize) -> PyResult<(Vec<DVector<f64>>, bool)> {
        let ndim = self.0.array(what)?.ndim();
        match ndim {
            1 => {
                let (_, v) = self.0.flat(what)?;
                if v.len() != n {
                    return Err(self.0.length_error(what, n, v.len()));
                }
                Ok((vec![DVector::from_vec(v)], true))
            }
            2 => {
                let m = matrix(&self.0, what, None, Some(n))?;
                Ok((
                    (0..m.nrows()).map(|i| m.row(i).transpose()).collect(),
                    false,
                ))
            }
            d => Err(self.0.shape_error(format!(
                "{what}: expected a point (n,) or points (k, n), got {d}-D"
            ))),
        }
    }
}

impl PointList<'_> {
    /// The points; their number is checked when `k` is given.
    pub fn get(&self, what: &str, k: Option<usize>) -> PyResult<Vec<Vector2<f64>>> {
        let m = matrix(&self.0, what, k, Some(2))?;
        Ok((0..m.nrows())
            .map(|i| Vector2::new(m[(i, 0)], m[(i, 1)]))
            .collect())
    }

    /// The points as two coordinate vectors (x, y).
    pub fn xy(&self, what: &str) -> PyResult<(Vec<f64>, Vec<f64>)> {
        let p = self.get(what, None)?;
        Ok(p.iter().map(|v| (v.x, v.y)).unzip())
    }
}

impl PerItem<'_> {
    /// `k` values: a scalar (0-D) is broadcast, otherwise the length must be `k` (a length-1
    /// array for several items is refused: it is more likely a mistake than a broadcast).
    pub fn get(&self, what: &str, k: usize) -> PyResult<Vec<f64>> {
        let (scalar, v) = self.0.flat(what)?;
        match v.len() {
            _ if scalar => Ok(vec![v[0]; k]),
            n if n == k => Ok(v),
            n => Err(self.0.shape_error(format!(
                "{what}: expected a scalar or length {k}, got length {n}"
            ))),
        }
    }
}

impl PerItemPair<'_> {
    /// `k` pairs: a scalar s is (s, s) for every item, a pair (2,) is every item's, otherwise
    /// the shape must be (k, 2).
    pub fn get(&self, what: &str, k: usize) -> PyResult<Vec<Vector2<f64>>> {
        let (shape, v) = self.0.finite(what)?;
        match shape.as_slice() {
            [] => Ok(vec![Vector2::repeat(v[0]); k]),
            [2] => Ok(vec![Vector2::new(v[0], v[1]); k]),
            [r, 2] if *r == k => Ok((0..k)
                .map(|i| Vector2::new(v[2 * i], v[2 * i + 1]))
                .collect()),
            s => Err(self.0.shape_error(format!(
                "{what}: expected shape ({k}, 2), (2,) or a scalar, got {s:?}"
            ))),
        }
    }
}

impl Ids<'_> {
    /// The ids. A non-integer, negative or huge value is an [`InvalidInputError`] (a value
    /// outside the domain, not a shape error); NaN / inf a [`NonFiniteError`].
    pub fn get(&self, what: &str) -> PyResult<Vec<usize>> {
        let (_, v) = self.0.flat(what)?;
        let mut ids = Vec::with_capacity(v.len());
        for (j, &x) in v.iter().enumerate() {
            // Integer in [0, u32::MAX] (x is finite): the round trip through u64 is exact
            // exactly then (a cheaper test than `fract`, a libm call on baseline x86-64).
            if !(x >= 0.0 && x <= u32::MAX as f64 && (x as u64) as f64 == x) {
                return Err(InvalidInputError::new_err(
                    self.0.py,
                    format!("{what}[{j}] = {x}: expected a non-negative integer"),
                ));
            }
            ids.push(x as usize);
        }
        Ok(ids)
    }
}

impl Array<'_> {
    /// Shape and row-major values of an array of `ndim` dimensions (NaN / inf kept).
    pub fn get(&self, what: &str, ndim: usize) -> PyResult<(Vec<usize>, Vec<f64>)> {
        let (shape, v) = self.0.raw(what)?;
        if shape.len() != ndim {
            return Err(self.0.shape_error(format!(
                "{what}: expected a {ndim}-D array, got {}-D",
                shape.len()
            )));
        }
        Ok((shape, v))
    }
}

/// A finite float scalar (ints and numpy scalars accepted, bools refused).
pub fn number(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    let py = obj.py();
    if obj.is_instance_of::<PyBool>() {
        return Err(ShapeError::new_err(
            py,
            format!("{what}: expected a number, got a bool"),
        ));
    }
    let v: f64 = obj
        .extract()
        .map_err(|_| ShapeError::new_err(py, format!("{what}: expected a number")))?;
    check_finite(py, &[v], what)?;
    Ok(v)
}

/// An optional bool flag (None: the default).
pub fn flag(obj: Option<&Bound<'_, PyAny>>, what: &str, default: bool) -> PyResult<bool> {
    match obj {
        Some(o) if !o.is_none() => o
            .cast::<PyBool>()
            .map(|b| b.is_true())
            .map_err(|_| ShapeError::new_err(o.py(), format!("{what}: expected True or False"))),
        _ => Ok(default),
    }
}

/// An optional positive integer (None: the default).
pub fn positive_count(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
    default: usize,
) -> PyResult<usize> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(default);
    };
    let py = o.py();
    let bad = || ShapeError::new_err(py, format!("{what}: expected a positive integer"));
    if o.is_instance_of::<PyBool>() {
        return Err(bad());
    }
    let v: i64 = o.extract().map_err(|_| bad())?;
    if v < 1 {
        return Err(InvalidInputError::new_err(
            py,
            format!("{what} must be at least 1, got {v}"),
        ));
    }
    Ok(v as usize)
}

/// An option enum parsed from its string in `extract`; the argument name is fixed.
macro_rules! option_arg {
    ($(#[$doc:meta])* $name:ident($target:ty), $arg:literal, $expected:literal,
     { $($text:literal => $value:expr),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Copy)]
        pub struct $name(pub $target);

        impl<'a, 'py> FromPyObject<'a, 'py> for $name {
            type Error = PyErr;
            fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
                let py = obj.py();
                let s: String = obj
                    .extract()
                    .map_err(|_| ShapeError::new_err(py, concat!($arg, ": expected a string")))?;
                match s.as_str() {
                    $($text => Ok($name($value)),)+
                    other => Err(ShapeError::new_err(
                        py,
                        format!(concat!($arg, ": expected ", $expected, ", got {:?}"), other),
                    )),
                }
            }
        }
    };
}

option_arg!(
    /// `shape`: "box" or "parallelotope" ("parallelogram" is accepted as its planar name; the
    /// bindings' methods keep no zonotopes, so "zonotope" is refused here).
    ShapeArg(Shape), "shape", "'box' or 'parallelotope'", {
        "box" => Shape::Box,
        "parallelotope" => Shape::Parallelotope,
        "parallelogram" => Shape::Parallelotope,
    }
);
option_arg!(
    /// `shape` of `LinearSetFilter`: "box", "parallelotope" or "zonotope".
    FilterShapeArg(Shape), "shape", "'box', 'parallelotope', 'zonotope' or 'constrained_zonotope'", {
        "box" => Shape::Box,
        "parallelotope" => Shape::Parallelotope,
        "parallelogram" => Shape::Parallelotope,
        "zonotope" => Shape::Zonotope,
        "constrained_zonotope" => Shape::ConstrainedZonotope,
    }
);
option_arg!(
    /// `refine` of `PoseEstimator.update`: "lp" or "sequential" (None: no refinement).
    RefineArg(RefineMode), "refine", "'lp', 'sequential' or None", {
        "lp" => RefineMode::Lp,
        "sequential" => RefineMode::Sequential,
    }
);
option_arg!(
    /// `method` of `Slam` (SPEC 5.2): "tight" (default) or "table-4.2" (Table 4.2 literally).
    SlamMethodArg(smest_core::SlamMethod), "method", "'tight' or 'table-4.2'", {
        "tight" => smest_core::SlamMethod::Tight,
        "table-4.2" => smest_core::SlamMethod::Table42,
    }
);
option_arg!(
    /// `method` of the map fusion: "clarabel" or "assignment".
    FusionMethodArg(FusionMethod), "method", "'clarabel' or 'assignment'", {
        "clarabel" => FusionMethod::Clarabel,
        "assignment" => FusionMethod::Assignment,
    }
);
option_arg!(
    /// `state` of the ttc trackers: "12" (full) or "8" (no translation).
    LayoutArg(StateLayout), "state", "'12' or '8'", {
        "12" => StateLayout::Full12,
        "8" => StateLayout::Reduced8,
    }
);
option_arg!(
    /// `matching` of the Kalman baseline: "inner" or "equal_volume".
    MatchingArg(CovarianceMatching), "matching", "'inner' or 'equal_volume'", {
        "inner" => CovarianceMatching::Inner,
        "equal_volume" => CovarianceMatching::EqualVolume,
    }
);

/// The motion model named by `model` of the ttc trackers (its parameter comes separately).
#[derive(Clone, Copy)]
pub enum Motion {
    /// "uniform": uniform approach (needs `tau0_guess`).
    Uniform,
    /// "random_walk".
    RandomWalk,
}

option_arg!(
    /// `model` of the ttc trackers: "uniform" or "random_walk".
    MotionArg(Motion), "model", "'uniform' or 'random_walk'", {
        "uniform" => Motion::Uniform,
        "random_walk" => Motion::RandomWalk,
    }
);

/// The model-error treatment named by `model_error` of the contour tracker (its parameters
/// come separately).
#[derive(Clone, Copy)]
pub enum ModelErrorKind {
    /// "bounded": the uniform-approach model error is bounded and added (SPEC 7).
    Bounded,
    /// "none": no model error term.
    None,
}

option_arg!(
    /// `model_error` of the contour tracker: "bounded" or "none".
    ModelErrorArg(ModelErrorKind), "model_error", "'bounded' or 'none'", {
        "bounded" => ModelErrorKind::Bounded,
        "none" => ModelErrorKind::None,
    }
);

/// The name of a set shape, as `shape` accepts it.
pub fn shape_name(s: Shape) -> &'static str {
    s.name()
}
