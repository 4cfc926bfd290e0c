//! A flag that stops long work early: the bindings set it on Ctrl-C.
//!
//! The integrators read it once per step (a relaxed atomic load, far below the cost of a
//! step), so a run stops within one step of the flag being set. Batches finish no new run
//! once it is set and report the runs they had not finished as interrupted.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A shared stop flag. `Interrupt::default()` can never be set: work runs to its end.
///
/// ```
/// use parastab_core::interrupt::Interrupt;
///
/// let stop = Interrupt::new();
/// let seen_by_the_work = stop.clone();
/// assert!(!seen_by_the_work.is_set());
/// stop.set();
/// assert!(seen_by_the_work.is_set());
/// assert!(!Interrupt::default().is_set());
/// ```
#[derive(Debug, Clone, Default)]
pub struct Interrupt(Option<Arc<AtomicBool>>);

impl Interrupt {
    /// A flag that can be set, and whose clones see it set.
    pub fn new() -> Self {
        Self(Some(Arc::new(AtomicBool::new(false))))
    }

    /// Ask the work that holds this flag (or a clone of it) to stop.
    pub fn set(&self) {
        if let Some(flag) = &self.0 {
            flag.store(true, Ordering::Relaxed);
        }
    }

    /// Whether the work should stop.
    #[inline]
    pub fn is_set(&self) -> bool {
        self.0
            .as_ref()
            .is_some_and(|flag| flag.load(Ordering::Relaxed))
    }
}

/// Two flags are equal when they are the same flag (or neither can be set), so options
/// that hold one compare as before.
impl PartialEq for Interrupt {
    fn eq(&self, other: &Self) -> bool {
        match (&self.0, &other.0) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}
