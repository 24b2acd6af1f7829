//! The boundaries where a dependency may still panic on bad input (the glTF reader, the ONNX runtime,
//! the importers as a whole) run behind [`catch`], so that a panic becomes that input's error instead of
//! taking the user's open scene and characters with it. The panic hook still prints the panic.

/// Runs `f`; a panic becomes `Err` with its message.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|panic| panic_text(panic.as_ref()))
}

/// The message of a caught panic.
pub fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_its_message() {
        assert_eq!(catch(|| 3), Ok(3));
        assert_eq!(catch(|| -> u8 { panic!("bad {}", 7) }), Err("bad 7".to_string()));
        assert_eq!(catch(|| -> u8 { std::panic::panic_any(5u32) }), Err("unknown panic".to_string()));
    }
}
