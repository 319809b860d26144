//! The read-only attributes of the classes, one line each.

/// A `#[pymethods]` block: first the class's plain getters, each written
/// `name(s) -> Type { value }` (`s` is `&self`) or `name(s, py: 'py) -> Type { value }` when
/// it builds a Python object (`name as Name(...)` for an attribute `Name` that is no Rust
/// function name), then the class's other methods as in any `#[pymethods]` block.
macro_rules! pymethods_with_getters {
    (
        $class:ident;
        getters {
            $(
                $(#[$doc:meta])*
                $name:ident $(as $pyname:ident)? ($s:ident $(, $py:ident: $lt:lifetime)?) -> $ty:ty { $($body:tt)* }
            )*
        }
        $($own:tt)*
    ) => {
        #[pymethods]
        impl $class {
            $(
                $(#[$doc])*
                #[getter $(($pyname))?]
                fn $name $(<$lt>)? (&self $(, $py: Python<$lt>)?) -> $ty {
                    let $s = self;
                    $($body)*
                }
            )*
            $($own)*
        }
    };
}
pub(crate) use pymethods_with_getters;
