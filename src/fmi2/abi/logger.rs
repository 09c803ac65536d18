//! The master's logger: a C-variadic callback, always called with the format "%s" and one
//! already formatted message (checklist 7).

use std::ffi::{c_void, CString};

use super::sys::{fmi2Status, fmi2String};
use crate::fmi2::instance::{Sink, Status};

pub(super) struct LoggerTarget {
    pub(super) logger:
        unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
    pub(super) environment: *mut c_void,
    pub(super) name: CString,
}

// The master's logger and environment pointer are used from whatever thread calls this
// instance; the master owns that contract (FMI 2.0.5 §2.1.5).
unsafe impl Send for LoggerTarget {}

impl LoggerTarget {
    fn call(&self, status: Status, category: &str, message: &str) {
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the logger was given by the master for this instance; "%s" with one
        // NUL-terminated string is the format every master can expand.
        unsafe {
            (self.logger)(
                self.environment,
                self.name.as_ptr(),
                status as fmi2Status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }

    pub(super) fn sink(self) -> Sink {
        Box::new(move |status: Status, category: &str, message: &str| {
            self.call(status, category, message)
        })
    }
}
