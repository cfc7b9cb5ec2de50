//! The FMI 2.0 co-simulation functions (`fmi2Functions.h`), each a C function over an
//! [`Instance`]: pointers checked, panics caught, errors reported through the importer's
//! logger and the returned status, never a crash of the host.

// Each function is the FMI 2.0 standard's of the same name, documented there.
#![allow(unsafe_code, non_snake_case, missing_docs, clippy::missing_safety_doc)]

use std::ffi::{CStr, CString, c_char, c_double, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::ffi::{slice, slice_mut, text};
use crate::instance::Instance;
use crate::{Error, state};

type Fmi2Status = c_int;
const OK: Fmi2Status = 0;
const DISCARD: Fmi2Status = 2;
const ERROR: Fmi2Status = 3;
const FATAL: Fmi2Status = 4;

/// `fmi2CoSimulation` of `fmi2Type`.
const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackLogger`: variadic, called with the message as its format.
type Logger = Option<
    unsafe extern "C" fn(
        env: *mut c_void,
        instance: *const c_char,
        status: Fmi2Status,
        category: *const c_char,
        message: *const c_char,
        ...
    ),
>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    logger: Logger,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    environment: *mut c_void,
}

/// An instance with what the importer gave for logging.
struct Component {
    instance: Instance,
    name: CString,
    logger: Logger,
    environment: *mut c_void,
    logging: bool,
}

impl Component {
    fn log(&self, status: Fmi2Status, category: &str, message: &str) {
        if !self.logging && status == OK {
            return;
        }
        log_to(
            self.logger,
            self.environment,
            &self.name,
            status,
            category,
            message,
        );
    }

    /// Reports `result`'s error, if any, as `status`.
    fn report(&self, result: Result<(), Error>, status: Fmi2Status) -> Fmi2Status {
        match result {
            Ok(()) => OK,
            Err(e) => {
                self.log(status, "logStatusError", &e.to_string());
                status
            }
        }
    }
}

fn log_to(
    logger: Logger,
    environment: *mut c_void,
    name: &CStr,
    status: Fmi2Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else {
        return;
    };
    let category = CString::new(category).unwrap_or_default();
    // The message is the format (as importers that do not expand arguments expect), its `%`
    // doubled for those that do.
    let message = CString::new(message.replace('\0', " ").replace('%', "%%")).unwrap_or_default();
    // SAFETY: the importer's logger, called as fmi2CallbackLogger is specified, with a format
    // that takes no argument.
    unsafe {
        logger(
            environment,
            name.as_ptr(),
            status,
            category.as_ptr(),
            message.as_ptr(),
        );
    }
}

/// The component behind `c`, or `None` for a null pointer.
///
/// # Safety
/// `c` is null or a pointer returned by [`fmi2Instantiate`] and not yet freed.
unsafe fn component<'a>(c: *mut c_void) -> Option<&'a mut Component> {
    // SAFETY: as the caller guarantees.
    unsafe { c.cast::<Component>().as_mut() }
}

/// Runs `f` on the component behind `c`, with panics turned into `fmi2Fatal`.
fn with(c: *mut c_void, f: impl FnOnce(&mut Component) -> Fmi2Status) -> Fmi2Status {
    // SAFETY: every importer passes back the pointer fmi2Instantiate returned.
    let Some(component) = (unsafe { component(c) }) else {
        return ERROR;
    };
    catch_unwind(AssertUnwindSafe(|| f(component))).unwrap_or(FATAL)
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Fmi2Status {
    with(c, |comp| {
        comp.logging = logging_on != 0;
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    let name = text(instance_name);
    // SAFETY: the importer's callbacks, or null.
    let callbacks = unsafe { functions.as_ref() };
    let (logger, environment) =
        callbacks.map_or((None, std::ptr::null_mut()), |f| (f.logger, f.environment));
    let cname = CString::new(name.clone()).unwrap_or_default();
    let fail = |e: Error| {
        let message = e.to_string();
        log_to(
            logger,
            environment,
            &cname,
            ERROR,
            "logStatusError",
            &message,
        );
        std::ptr::null_mut()
    };
    let made = catch_unwind(|| -> Result<Instance, Error> {
        if fmu_type != CO_SIMULATION {
            return Err(Error::CoSimulationOnly {
                name: name.clone(),
                kind: fmu_type,
            });
        }
        Instance::open(&text(resource_location), &text(guid), "GUID")
    });
    match made {
        Ok(Ok(instance)) => Box::into_raw(Box::new(Component {
            instance,
            name: cname,
            logger,
            environment,
            logging: logging_on != 0,
        }))
        .cast(),
        Ok(Err(message)) => fail(message),
        Err(_) => fail(Error::Panicked {
            name,
            what: "instantiation",
        }),
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        // SAFETY: the pointer fmi2Instantiate made with Box::into_raw, freed once.
        drop(unsafe { Box::from_raw(c.cast::<Component>()) });
    }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: c_double,
    start_time: c_double,
    stop_time_defined: c_int,
    stop_time: c_double,
) -> Fmi2Status {
    with(c, |comp| {
        let stop = (stop_time_defined != 0).then_some(stop_time);
        comp.instance.setup(start_time, stop);
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, |comp| {
        comp.instance.enter_initialization();
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, |comp| {
        let done = comp.instance.exit_initialization();
        comp.report(done, ERROR)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    with(c, |comp| {
        comp.instance.terminate();
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    with(c, |comp| {
        comp.instance.reset();
        OK
    })
}

/// Gets `n` values at `vr` into `value` through `get`.
fn get_values<T>(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut T,
    get: impl Fn(&Instance, u32) -> Result<T, Error>,
) -> Fmi2Status {
    with(c, |comp| {
        // SAFETY: the importer's arrays of n elements.
        let (Some(vr), Some(value)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(value, n) })
        else {
            return comp.report(Err(NULL_VALUES), ERROR);
        };
        for (r, out) in vr.iter().zip(value.iter_mut()) {
            match get(&comp.instance, *r) {
                Ok(x) => *out = x,
                Err(e) => return comp.report(Err(e), ERROR),
            }
        }
        OK
    })
}

/// Sets `n` values at `vr` from `value` through `set`.
fn set_values<T: Copy>(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const T,
    set: impl Fn(&mut Instance, u32, T) -> Result<(), Error>,
) -> Fmi2Status {
    with(c, |comp| {
        // SAFETY: the importer's arrays of n elements.
        let (Some(vr), Some(value)) = (unsafe { slice(vr, n) }, unsafe { slice(value, n) }) else {
            return comp.report(Err(NULL_VALUES), ERROR);
        };
        for (r, x) in vr.iter().zip(value) {
            if let Err(e) = set(&mut comp.instance, *r, *x) {
                return comp.report(Err(e), ERROR);
            }
        }
        OK
    })
}

/// What a null array of values is.
const NULL_VALUES: Error = Error::Null {
    what: "an array of values",
};

/// Variable `reference`, an Integer, asked for as a Real, or the other way round.
fn mistyped(reference: u32, integer: bool) -> Error {
    let (found, expected) = if integer {
        ("an Integer", "a Real")
    } else {
        ("a Real", "an Integer")
    };
    Error::Type {
        reference,
        found,
        expected,
    }
}

fn real(instance: &Instance, r: u32) -> Result<f64, Error> {
    if instance.is_integer(r)? {
        return Err(mistyped(r, true));
    }
    instance.get(r)
}

fn integer(instance: &Instance, r: u32) -> Result<c_int, Error> {
    if !instance.is_integer(r)? {
        return Err(mistyped(r, false));
    }
    Ok(instance.get(r)? as c_int)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut c_double,
) -> Fmi2Status {
    get_values(c, vr, n, value, real)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> Fmi2Status {
    get_values(c, vr, n, value, integer)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> Fmi2Status {
    get_values(c, vr, n, value, |_, reference| {
        Err::<c_int, _>(Error::NoneOfType {
            reference,
            kind: "Boolean",
        })
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut *const c_char,
) -> Fmi2Status {
    get_values(c, vr, n, value, |_, reference| {
        Err::<*const c_char, _>(Error::NoneOfType {
            reference,
            kind: "String",
        })
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const c_double,
) -> Fmi2Status {
    set_values(c, vr, n, value, |i, r, x| {
        if i.is_integer(r)? {
            return Err(mistyped(r, true));
        }
        i.set(r, x)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> Fmi2Status {
    set_values(c, vr, n, value, |i, r, _: c_int| {
        i.is_integer(r)?;
        Err(Error::Output {
            name: format!("the variable {r}"),
        })
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> Fmi2Status {
    set_values(c, vr, n, value, |_, reference, _: c_int| {
        Err(Error::NoneOfType {
            reference,
            kind: "Boolean",
        })
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const *const c_char,
) -> Fmi2Status {
    set_values(c, vr, n, value, |_, reference, _: *const c_char| {
        Err(Error::NoneOfType {
            reference,
            kind: "String",
        })
    })
}

/// A capability the model description declares absent.
fn unsupported(c: *mut c_void, function: &'static str) -> Fmi2Status {
    with(c, |comp| {
        let why = "not supported by this FMU";
        comp.report(Err(Error::Unsupported { function, why }), ERROR)
    })
}

/// Runs a state function `f` on the component behind `c`, its error reported under `what`.
fn with_state(
    c: *mut c_void,
    what: &'static str,
    f: impl FnOnce(&mut Instance) -> Result<(), Error>,
) -> Fmi2Status {
    with(c, |comp| {
        let result = f(&mut comp.instance).map_err(|e| e.in_function(what));
        comp.report(result, ERROR)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, s: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: the importer's pointer to its state handle (FMI 2.0 sec. 2.1.8).
    with_state(c, "fmi2GetFMUstate", |i| unsafe { state::get(i, s) })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, s: *mut c_void) -> Fmi2Status {
    // SAFETY: a handle this FMU returned.
    with_state(c, "fmi2SetFMUstate", |i| unsafe { state::set(i, s) })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, s: *mut *mut c_void) -> Fmi2Status {
    // SAFETY: the importer's pointer to a handle this FMU returned.
    with_state(c, "fmi2FreeFMUstate", |_| {
        unsafe { state::free(s) };
        Ok(())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    s: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    // SAFETY: a handle this FMU returned and the importer's output pointer.
    with_state(c, "fmi2SerializedFMUstateSize", |_| unsafe {
        state::size(s, size)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    s: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    // SAFETY: a handle this FMU returned and the importer's buffer of `size` bytes.
    with_state(c, "fmi2SerializeFMUstate", |_| unsafe {
        state::serialize(s, bytes.cast(), size)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    s: *mut *mut c_void,
) -> Fmi2Status {
    // SAFETY: the importer's buffer of `size` bytes and its pointer to a state handle.
    with_state(c, "fmi2DeSerializeFMUstate", |_| unsafe {
        state::deserialize(bytes.cast(), size, s)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknown: *const c_uint,
    _n_unknown: usize,
    _known: *const c_uint,
    _n_known: usize,
    _dv_known: *const c_double,
    _dv_unknown: *mut c_double,
) -> Fmi2Status {
    unsupported(c, "fmi2GetDirectionalDerivative")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *const c_double,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2SetRealInputDerivatives (inputs are held over a step)",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *mut c_double,
) -> Fmi2Status {
    unsupported(c, "fmi2GetRealOutputDerivatives")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(
    c: *mut c_void,
    current: c_double,
    step: c_double,
    _no_set_prior: c_int,
) -> Fmi2Status {
    with(c, |comp| {
        let done = comp.instance.step(current, step);
        comp.report(done, ERROR)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    unsupported(c, "fmi2CancelStep (steps are never asynchronous)")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    with(c, |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: *mut c_void,
    kind: c_int,
    value: *mut c_double,
) -> Fmi2Status {
    /// `fmi2LastSuccessfulTime`.
    const LAST_SUCCESSFUL_TIME: c_int = 2;
    with(c, |comp| {
        if kind != LAST_SUCCESSFUL_TIME || value.is_null() {
            return DISCARD;
        }
        // SAFETY: the importer's pointer to one value, checked non-null.
        unsafe { *value = comp.instance.time() };
        OK
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    with(c, |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    with(c, |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    with(c, |_| DISCARD)
}
