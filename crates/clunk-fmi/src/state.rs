//! The FMU state functions that FMI 2.0 (sec. 2.1.8) and FMI 3.0 (sec. 2.2.6.4) share: an
//! instance's whole state saved behind an opaque handle ([`Saved`], owned by the FMU until
//! freed), set back, and serialized to bytes that a fresh instance of the same FMU reads.
//! Each function checks the importer's pointers and says what is wrong.

#![allow(unsafe_code)]

use std::ffi::c_void;

use crate::Error;
use crate::ffi::{slice, slice_mut};
use crate::instance::{Instance, Saved};

/// Stores `saved` behind the importer's handle `state`: into the state it names when it is
/// not null (the standard's "overwrite"), else into a new one.
///
/// # Safety
/// `state` is null or points to null or to a handle this FMU returned and has not freed.
unsafe fn store(state: *mut *mut c_void, saved: Saved) -> Result<(), Error> {
    // SAFETY: as the caller guarantees; null is refused.
    let slot = unsafe { state.as_mut() }.ok_or(Error::Null {
        what: "the FMU state pointer",
    })?;
    // SAFETY: as the caller guarantees.
    match unsafe { slot.cast::<Saved>().as_mut() } {
        Some(old) => *old = saved,
        None => *slot = Box::into_raw(Box::new(saved)).cast(),
    }
    Ok(())
}

/// The saved state behind the handle `state`.
///
/// # Safety
/// `state` is null or a handle this FMU returned and has not freed.
unsafe fn saved<'a>(state: *mut c_void) -> Result<&'a Saved, Error> {
    // SAFETY: as the caller guarantees; null is refused.
    unsafe { state.cast::<Saved>().as_ref() }.ok_or(Error::Null {
        what: "the FMU state",
    })
}

/// `fmiXGetFMUstate`.
///
/// # Safety
/// As [`store`].
pub(crate) unsafe fn get(instance: &Instance, state: *mut *mut c_void) -> Result<(), Error> {
    // SAFETY: as the caller guarantees.
    unsafe { store(state, instance.save()) }
}

/// `fmiXSetFMUstate`.
///
/// # Safety
/// As [`saved`].
pub(crate) unsafe fn set(instance: &mut Instance, state: *mut c_void) -> Result<(), Error> {
    // SAFETY: as the caller guarantees.
    instance.load(unsafe { saved(state) }?)
}

/// `fmiXFreeFMUstate`: frees the state and sets the handle to null.
///
/// # Safety
/// As [`store`].
pub(crate) unsafe fn free(state: *mut *mut c_void) {
    // SAFETY: as the caller guarantees.
    if let Some(slot) = unsafe { state.as_mut() }
        && !slot.is_null()
    {
        // SAFETY: made by Box::into_raw in `store`, not yet freed.
        drop(unsafe { Box::from_raw(slot.cast::<Saved>()) });
        *slot = std::ptr::null_mut();
    }
}

/// `fmiXSerializedFMUstateSize`.
///
/// # Safety
/// As [`saved`]; `size` is null or points to a `size_t`.
pub(crate) unsafe fn size(state: *mut c_void, size: *mut usize) -> Result<(), Error> {
    // SAFETY: as the caller guarantees.
    let n = unsafe { saved(state) }?.to_bytes().len();
    // SAFETY: as the caller guarantees; null is refused.
    *unsafe { size.as_mut() }.ok_or(Error::Null {
        what: "the size pointer",
    })? = n;
    Ok(())
}

/// `fmiXSerializeFMUstate`: the state's bytes into the importer's buffer of `size` bytes.
///
/// # Safety
/// As [`saved`]; `bytes` points to `size` writable bytes.
pub(crate) unsafe fn serialize(
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Result<(), Error> {
    // SAFETY: as the caller guarantees.
    let encoded = unsafe { saved(state) }?.to_bytes();
    // SAFETY: as the caller guarantees; null is refused.
    let out = unsafe { slice_mut(bytes, size) }.ok_or(Error::Null { what: "the buffer" })?;
    if out.len() != encoded.len() {
        return Err(Error::Buffer {
            size,
            needed: encoded.len(),
        });
    }
    out.copy_from_slice(&encoded);
    Ok(())
}

/// `fmiXDeSerializeFMUstate`: a state from the importer's `size` bytes, behind `state`.
///
/// # Safety
/// `bytes` points to `size` readable bytes; `state` as in [`store`].
pub(crate) unsafe fn deserialize(
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Result<(), Error> {
    // SAFETY: as the caller guarantees; null is refused.
    let bytes = unsafe { slice(bytes, size) }.ok_or(Error::Null { what: "the buffer" })?;
    let saved = Saved::from_bytes(bytes)?;
    // SAFETY: as the caller guarantees.
    unsafe { store(state, saved) }
}
