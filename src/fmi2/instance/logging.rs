//! Messages to the master's logger, per log category (checklist 7).

use super::{allowed, Instance, State, Status};
use crate::fmi2::model::{Category, Log, Model, LOG_CATEGORIES};

/// Where messages go: the master's logger, reached through the C ABI.
pub type Sink = Box<dyn FnMut(Status, &str, &str) + Send>;

pub(super) struct Logger {
    pub(super) sink: Sink,
    pub(super) enabled: [bool; LOG_CATEGORIES.len()],
}

impl Logger {
    pub(super) fn emit(&mut self, category: Category, status: Status, message: &str) {
        if self.enabled[category as usize] {
            (self.sink)(status, category.name(), message);
        }
    }
}

impl Log for Logger {
    fn enabled(&self, category: Category) -> bool {
        self.enabled[category as usize]
    }
    fn log(&mut self, category: Category, message: &str) {
        let status = match category {
            Category::Error => Status::Error,
            Category::Fatal => Status::Fatal,
            Category::Discard => Status::Discard,
            Category::Warning | Category::StepSize => Status::Warning,
            Category::Events | Category::Calls => Status::Ok,
        };
        self.emit(category, status, message);
    }
}

impl<M: Model> Instance<M> {
    /// Logs an error (always enabled unless the master disabled the category).
    pub fn error(&mut self, message: &str) -> Status {
        self.logger.emit(Category::Error, Status::Error, message);
        Status::Error
    }

    /// Logs a fatal error and moves to the `fatal` state.
    pub fn fatal(&mut self, message: &str) -> Status {
        self.state = State::Fatal;
        self.logger.emit(Category::Fatal, Status::Fatal, message);
        Status::Fatal
    }

    pub(super) fn event(&mut self, message: impl FnOnce() -> String) {
        if self.logger.enabled(Category::Events) {
            let text = message();
            self.logger.emit(Category::Events, Status::Ok, &text);
        }
    }

    /// Logs the call in category `logCalls` (only formatted when enabled).
    pub fn trace(&mut self, message: impl FnOnce() -> String) {
        if self.logger.enabled(Category::Calls) {
            let text = message();
            self.logger.emit(Category::Calls, Status::Ok, &text);
        }
    }

    /// `fmi2SetDebugLogging`: with no categories, switches all of them.
    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> Status {
        if let Err(s) = self.check_state("fmi2SetDebugLogging", allowed::SET_DEBUG_LOGGING) {
            return s;
        }
        let mut indices = Vec::with_capacity(categories.len());
        for name in categories {
            match LOG_CATEGORIES.iter().position(|(c, _)| c == name) {
                Some(i) => indices.push(i),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|(c, _)| *c).collect();
                    return self.error(&format!(
                        "fmi2SetDebugLogging: unknown log category {name:?}; known: {}",
                        known.join(", ")
                    ));
                }
            }
        }
        if indices.is_empty() {
            self.logger.enabled = [logging_on; LOG_CATEGORIES.len()];
        } else {
            for i in indices {
                self.logger.enabled[i] = logging_on;
            }
        }
        Status::Ok
    }
}
