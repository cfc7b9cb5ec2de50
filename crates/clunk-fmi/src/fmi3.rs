//! The FMI 3.0 co-simulation functions (`fmi3Functions.h`) over the same [`Instance`] as
//! FMI 2.0: pointers checked, panics caught, errors reported through the importer's
//! `logMessage` and the returned status. The variables are `Float64` (reals) and `Int32`
//! (contact states, impact counts), with the independent variable `time` at value
//! reference 0; every other type, model exchange, scheduled execution, clocks and event mode
//! are declared absent in the model description and refused here.

// Each function is the FMI 3.0 standard's of the same name, documented there.
#![allow(unsafe_code, non_snake_case, missing_docs, clippy::missing_safety_doc)]

use std::ffi::{CString, c_char, c_double, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::ffi::{slice, slice_mut, text};
use crate::instance::Instance;
use crate::{Error, state};

type Fmi3Status = i32;
const OK: Fmi3Status = 0;
const ERROR: Fmi3Status = 3;
const FATAL: Fmi3Status = 4;

/// `fmi3LogMessageCallback`.
type LogMessage = Option<
    unsafe extern "C" fn(
        environment: *mut c_void,
        status: Fmi3Status,
        category: *const c_char,
        message: *const c_char,
    ),
>;

/// An instance with what the importer gave for logging.
struct Component {
    instance: Instance,
    log: LogMessage,
    environment: *mut c_void,
    logging: bool,
}

fn log_to(log: LogMessage, environment: *mut c_void, status: Fmi3Status, message: &str) {
    let Some(log) = log else {
        return;
    };
    let category = if status == OK {
        c"logEvents"
    } else {
        c"logStatusError"
    };
    let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the importer's callback, called as fmi3LogMessageCallback is specified.
    unsafe { log(environment, status, category.as_ptr(), message.as_ptr()) };
}

impl Component {
    fn report(&self, result: Result<(), Error>) -> Fmi3Status {
        match result {
            Ok(()) => OK,
            Err(e) => {
                log_to(self.log, self.environment, ERROR, &e.to_string());
                ERROR
            }
        }
    }
}

/// Runs `f` on the component behind `instance`, with panics turned into `fmi3Fatal`.
fn with(instance: *mut c_void, f: impl FnOnce(&mut Component) -> Fmi3Status) -> Fmi3Status {
    // SAFETY: every importer passes back the pointer fmi3InstantiateCoSimulation returned.
    let Some(component) = (unsafe { instance.cast::<Component>().as_mut() }) else {
        return ERROR;
    };
    catch_unwind(AssertUnwindSafe(|| f(component))).unwrap_or(FATAL)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: *mut c_void,
    logging_on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> Fmi3Status {
    with(instance, |comp| {
        comp.logging = logging_on;
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate: *const u32,
    _n_required: usize,
    environment: *mut c_void,
    log: LogMessage,
    _intermediate_update: *mut c_void,
) -> *mut c_void {
    let name = text(instance_name);
    let made = catch_unwind(|| -> Result<Instance, Error> {
        Instance::open(&text(resource_path), &text(token), "instantiation token")
    });
    match made {
        Ok(Ok(instance)) => Box::into_raw(Box::new(Component {
            instance,
            log,
            environment,
            logging: logging_on,
        }))
        .cast(),
        Ok(Err(e)) => {
            log_to(log, environment, ERROR, &e.to_string());
            std::ptr::null_mut()
        }
        Err(_) => {
            log_to(
                log,
                environment,
                FATAL,
                &format!("{name}: instantiation panicked"),
            );
            std::ptr::null_mut()
        }
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    environment: *mut c_void,
    log: LogMessage,
) -> *mut c_void {
    log_to(
        log,
        environment,
        ERROR,
        "this FMU is for co-simulation only: model exchange is not supported",
    );
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    environment: *mut c_void,
    log: LogMessage,
    _clock_update: *mut c_void,
    _lock_preemption: *mut c_void,
    _unlock_preemption: *mut c_void,
) -> *mut c_void {
    log_to(
        log,
        environment,
        ERROR,
        "this FMU is for co-simulation only: scheduled execution is not supported",
    );
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    if !instance.is_null() {
        // SAFETY: the pointer fmi3InstantiateCoSimulation made with Box::into_raw, freed once.
        drop(unsafe { Box::from_raw(instance.cast::<Component>()) });
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: c_double,
    start_time: c_double,
    stop_time_defined: bool,
    stop_time: c_double,
) -> Fmi3Status {
    with(instance, |comp| {
        comp.instance
            .setup(start_time, stop_time_defined.then_some(stop_time));
        comp.instance.enter_initialization();
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> Fmi3Status {
    with(instance, |comp| {
        let done = comp.instance.exit_initialization();
        comp.report(done)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> Fmi3Status {
    with(instance, |comp| {
        comp.instance.terminate();
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> Fmi3Status {
    with(instance, |comp| {
        comp.instance.reset();
        OK
    })
}

/// The value of `reference`: 0 is the independent variable `time`.
fn value(instance: &Instance, reference: u32, integer: bool) -> Result<f64, Error> {
    if reference == 0 {
        return if integer {
            Err(Error::Time {
                why: "is a Float64, not an Int32",
            })
        } else {
            Ok(instance.time())
        };
    }
    let (found, expected) = match (instance.is_integer(reference)?, integer) {
        (true, false) => ("an Int32", "a Float64"),
        (false, true) => ("a Float64", "an Int32"),
        _ => return instance.get(reference),
    };
    Err(Error::Type {
        reference,
        found,
        expected,
    })
}

/// Every variable is a scalar: as many values as value references.
fn scalars(n_refs: usize, n_values: usize) -> Result<(), Error> {
    if n_values == n_refs {
        Ok(())
    } else {
        Err(Error::Lengths {
            references: n_refs,
            values: n_values,
        })
    }
}

/// Gets scalar values: `n_values` must equal `n_refs`.
fn get_values<T>(
    instance: *mut c_void,
    refs: *const u32,
    n_refs: usize,
    values: *mut T,
    n_values: usize,
    convert: impl Fn(f64) -> T,
    integer: bool,
) -> Fmi3Status {
    with(instance, |comp| {
        if let Err(e) = scalars(n_refs, n_values) {
            return comp.report(Err(e));
        }
        // SAFETY: the importer's arrays of n_refs elements.
        let (Some(refs), Some(values)) = (unsafe { slice(refs, n_refs) }, unsafe {
            slice_mut(values, n_values)
        }) else {
            return comp.report(Err(Error::Null {
                what: "an array of values",
            }));
        };
        for (r, out) in refs.iter().zip(values.iter_mut()) {
            match value(&comp.instance, *r, integer) {
                Ok(x) => *out = convert(x),
                Err(e) => return comp.report(Err(e)),
            }
        }
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: *mut c_void,
    refs: *const u32,
    n_refs: usize,
    values: *mut c_double,
    n_values: usize,
) -> Fmi3Status {
    get_values(instance, refs, n_refs, values, n_values, |x| x, false)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt32(
    instance: *mut c_void,
    refs: *const u32,
    n_refs: usize,
    values: *mut i32,
    n_values: usize,
) -> Fmi3Status {
    get_values(instance, refs, n_refs, values, n_values, |x| x as i32, true)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: *mut c_void,
    refs: *const u32,
    n_refs: usize,
    values: *const c_double,
    n_values: usize,
) -> Fmi3Status {
    with(instance, |comp| {
        if let Err(e) = scalars(n_refs, n_values) {
            return comp.report(Err(e));
        }
        // SAFETY: the importer's arrays of n_refs elements.
        let (Some(refs), Some(values)) = (unsafe { slice(refs, n_refs) }, unsafe {
            slice(values, n_values)
        }) else {
            return comp.report(Err(Error::Null {
                what: "an array of values",
            }));
        };
        for (r, x) in refs.iter().zip(values) {
            let set = if *r == 0 {
                Err(Error::Time {
                    why: "cannot be set",
                })
            } else {
                comp.instance.set(*r, *x)
            };
            if let Err(e) = set {
                return comp.report(Err(e));
            }
        }
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    current: c_double,
    step: c_double,
    _no_set_prior: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut c_double,
) -> Fmi3Status {
    with(instance, |comp| {
        let done = comp.instance.step(current, step);
        let failed = done.is_err();
        // SAFETY: the importer's out-parameters, each written only when not null.
        unsafe {
            for (p, x) in [
                (event_handling_needed, false),
                (terminate_simulation, failed),
                (early_return, false),
            ] {
                if let Some(p) = p.as_mut() {
                    *p = x;
                }
            }
            if let Some(p) = last_successful_time.as_mut() {
                *p = comp.instance.time();
            }
        }
        comp.report(done)
    })
}

/// Functions for what the model description declares absent: each logs why and returns
/// `fmi3Error`.
macro_rules! refused {
    ($($name:ident($($arg:ident: $ty:ty),*) $why:literal;)*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(instance: *mut c_void, $(_: $ty),*) -> Fmi3Status {
                with(instance, |comp| {
                    comp.report(Err(Error::Unsupported {
                        function: stringify!($name),
                        why: $why,
                    }))
                })
            }
        )*
    };
}

/// Runs a state function `f` on the instance behind `instance`, its error reported under `what`.
fn with_state(
    instance: *mut c_void,
    what: &'static str,
    f: impl FnOnce(&mut Instance) -> Result<(), Error>,
) -> Fmi3Status {
    with(instance, |comp| {
        let result = f(&mut comp.instance).map_err(|e| e.in_function(what));
        comp.report(result)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(instance: *mut c_void, s: *mut *mut c_void) -> Fmi3Status {
    // SAFETY: the importer's pointer to its state handle (FMI 3.0 sec. 2.2.6.4).
    with_state(instance, "fmi3GetFMUState", |i| unsafe { state::get(i, s) })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(instance: *mut c_void, s: *mut c_void) -> Fmi3Status {
    // SAFETY: a handle this FMU returned.
    with_state(instance, "fmi3SetFMUState", |i| unsafe { state::set(i, s) })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: *mut c_void,
    s: *mut *mut c_void,
) -> Fmi3Status {
    // SAFETY: the importer's pointer to a handle this FMU returned.
    with_state(instance, "fmi3FreeFMUState", |_| {
        unsafe { state::free(s) };
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: *mut c_void,
    s: *mut c_void,
    size: *mut usize,
) -> Fmi3Status {
    // SAFETY: a handle this FMU returned and the importer's output pointer.
    with_state(instance, "fmi3SerializedFMUStateSize", |_| unsafe {
        state::size(s, size)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: *mut c_void,
    s: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    // SAFETY: a handle this FMU returned and the importer's buffer of `size` bytes.
    with_state(instance, "fmi3SerializeFMUState", |_| unsafe {
        state::serialize(s, bytes, size)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: *mut c_void,
    bytes: *const u8,
    size: usize,
    s: *mut *mut c_void,
) -> Fmi3Status {
    // SAFETY: the importer's buffer of `size` bytes and its pointer to a state handle.
    with_state(instance, "fmi3DeserializeFMUState", |_| unsafe {
        state::deserialize(bytes, size, s)
    })
}

/// Getters and setters of the types this FMU has no variable of.
macro_rules! absent_types {
    ($($get:ident, $set:ident, $t:ty;)*) => {
        refused! {
            $(
                $get(r: *const u32, n: usize, v: *mut $t, nv: usize) "this FMU has no variable of this type";
                $set(r: *const u32, n: usize, v: *const $t, nv: usize) "this FMU has no variable of this type";
            )*
        }
    };
}

absent_types! {
    fmi3GetFloat32, fmi3SetFloat32, f32;
    fmi3GetInt8, fmi3SetInt8, i8;
    fmi3GetUInt8, fmi3SetUInt8, u8;
    fmi3GetInt16, fmi3SetInt16, i16;
    fmi3GetUInt16, fmi3SetUInt16, u16;
    fmi3GetUInt32, fmi3SetUInt32, u32;
    fmi3GetInt64, fmi3SetInt64, i64;
    fmi3GetUInt64, fmi3SetUInt64, u64;
    fmi3GetBoolean, fmi3SetBoolean, bool;
    fmi3GetString, fmi3SetString, *const c_char;
}

refused! {
    fmi3SetInt32(r: *const u32, n: usize, v: *const i32, nv: usize) "the Int32 variables are outputs";
    fmi3GetBinary(r: *const u32, n: usize, s: *mut usize, v: *mut *const u8, nv: usize) "this FMU has no Binary variable";
    fmi3SetBinary(r: *const u32, n: usize, s: *const usize, v: *const *const u8, nv: usize) "this FMU has no Binary variable";
    fmi3GetClock(r: *const u32, n: usize, v: *mut bool) "this FMU has no clock";
    fmi3SetClock(r: *const u32, n: usize, v: *const bool) "this FMU has no clock";
    fmi3GetIntervalDecimal(r: *const u32, n: usize, i: *mut c_double, q: *mut i32) "this FMU has no clock";
    fmi3GetIntervalFraction(r: *const u32, n: usize, c: *mut u64, s: *mut u64, q: *mut i32) "this FMU has no clock";
    fmi3GetShiftDecimal(r: *const u32, n: usize, s: *mut c_double) "this FMU has no clock";
    fmi3GetShiftFraction(r: *const u32, n: usize, c: *mut u64, s: *mut u64) "this FMU has no clock";
    fmi3SetIntervalDecimal(r: *const u32, n: usize, i: *const c_double) "this FMU has no clock";
    fmi3SetIntervalFraction(r: *const u32, n: usize, c: *const u64, s: *const u64) "this FMU has no clock";
    fmi3SetShiftDecimal(r: *const u32, n: usize, s: *const c_double) "this FMU has no clock";
    fmi3SetShiftFraction(r: *const u32, n: usize, c: *const u64, s: *const u64) "this FMU has no clock";
    fmi3ActivateModelPartition(r: u32, t: c_double) "this FMU has no clock";
    fmi3EvaluateDiscreteStates() "this FMU has no event mode";
    fmi3EnterEventMode() "this FMU has no event mode";
    fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c: *mut bool, d: *mut bool, e: *mut bool, t: *mut c_double) "this FMU has no event mode";
    fmi3EnterConfigurationMode() "this FMU has no structural parameters";
    fmi3ExitConfigurationMode() "this FMU has no structural parameters";
    fmi3EnterStepMode() "this FMU has no event mode: it is always in step mode";
    fmi3EnterContinuousTimeMode() "this FMU is for co-simulation only";
    fmi3CompletedIntegratorStep(a: bool, b: *mut bool, c: *mut bool) "this FMU is for co-simulation only";
    fmi3SetTime(t: c_double) "this FMU is for co-simulation only";
    fmi3SetContinuousStates(x: *const c_double, n: usize) "this FMU is for co-simulation only";
    fmi3GetContinuousStateDerivatives(x: *mut c_double, n: usize) "this FMU is for co-simulation only";
    fmi3GetEventIndicators(x: *mut c_double, n: usize) "this FMU is for co-simulation only";
    fmi3GetContinuousStates(x: *mut c_double, n: usize) "this FMU is for co-simulation only";
    fmi3GetNominalsOfContinuousStates(x: *mut c_double, n: usize) "this FMU is for co-simulation only";
    fmi3GetNumberOfEventIndicators(n: *mut usize) "this FMU is for co-simulation only";
    fmi3GetNumberOfContinuousStates(n: *mut usize) "this FMU is for co-simulation only";
    fmi3GetNumberOfVariableDependencies(r: u32, n: *mut usize) "variable dependencies are not given";
    fmi3GetVariableDependencies(r: u32, a: *mut usize, b: *mut u32, c: *mut usize, d: *mut i32, n: usize) "variable dependencies are not given";
    fmi3GetDirectionalDerivative(a: *const u32, b: usize, c: *const u32, d: usize, e: *const c_double, f: usize, g: *mut c_double, h: usize) "derivatives are not provided";
    fmi3GetAdjointDerivative(a: *const u32, b: usize, c: *const u32, d: usize, e: *const c_double, f: usize, g: *mut c_double, h: usize) "derivatives are not provided";
    fmi3GetOutputDerivatives(a: *const u32, b: usize, c: *const i32, d: *mut c_double, e: usize) "output derivatives are not provided";
}
