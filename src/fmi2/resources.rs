//! `fmuResourceLocation` (FMI 2.0.5 §2.1.5): the URI of the unzipped FMU's `resources`
//! folder, turned into a local path for the models that read files there.

use std::path::{Path, PathBuf};

/// The local folder named by a `file:` URI, if it is one: `file:///abs/path`,
/// `file://localhost/abs/path`, `file:/abs/path` (the form some masters write), Windows'
/// `file:///C:/dir`, with %-escapes decoded. `None` for any other scheme, a remote host
/// or a malformed escape.
pub fn resource_dir(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let path = if let Some(after) = rest.strip_prefix("//") {
        // Authority: empty or localhost; anything else is a remote host.
        let slash = after.find('/')?;
        let host = &after[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        &after[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return None;
    }
    let decoded = percent_decode(path)?;
    // /C:/dir -> C:/dir (a drive letter after the leading slash).
    let bytes = decoded.as_bytes();
    let windows_drive = bytes.len() >= 3
        && bytes[1].is_ascii_alphabetic()
        && bytes[2] == b':'
        && (bytes.len() == 3 || bytes[3] == b'/');
    let local = if windows_drive {
        decoded[1..].to_string()
    } else {
        decoded
    };
    Some(PathBuf::from(local))
}

/// The `file:` URI of a local absolute path, the inverse of [`resource_dir`]:
/// `file:///tmp/x` on Unix, `file:///C:/dir/x` for `C:\dir\x` on Windows (backslashes
/// become slashes), every byte but the unreserved ones, `/` and a drive's `:` %-escaped.
pub fn file_uri(path: &Path) -> String {
    let text = path.to_string_lossy().replace('\\', "/");
    let bytes = text.as_bytes();
    let drive = bytes.len() >= 2 && bytes[0].is_ascii_alphabetic() && bytes[1] == b':';
    let mut uri = String::from(if drive { "file:///" } else { "file://" });
    for (i, &b) in bytes.iter().enumerate() {
        let keep = b.is_ascii_alphanumeric()
            || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/')
            || (drive && i == 1);
        if keep {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

fn percent_decode(s: &str) -> Option<String> {
    let mut out = Vec::with_capacity(s.len());
    let bytes = s.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::{file_uri, resource_dir};

    #[test]
    fn file_uri_is_the_inverse_of_resource_dir() {
        use std::path::{Path, PathBuf};
        for path in ["/tmp/fmu/resources", "/tmp/a dir/%x#y/r\u{e9}s", "/"] {
            let uri = file_uri(Path::new(path));
            assert!(uri.starts_with("file:///"), "{uri}");
            assert!(!uri.contains(' ') && !uri.contains('#'), "{uri}");
            assert_eq!(resource_dir(&uri), Some(PathBuf::from(path)), "{uri}");
        }
        // A Windows path (as wine and Windows give it), whatever the host platform.
        let uri = file_uri(Path::new("C:\\users\\me\\Temp\\.tmp1\\resources"));
        assert_eq!(uri, "file:///C:/users/me/Temp/.tmp1/resources");
        assert_eq!(
            resource_dir(&uri),
            Some(PathBuf::from("C:/users/me/Temp/.tmp1/resources"))
        );
    }
    use std::path::PathBuf;

    #[test]
    fn local_file_uris_in_the_forms_masters_write() {
        let p = |s: &str| Some(PathBuf::from(s));
        assert_eq!(
            resource_dir("file:///tmp/fmu/resources"),
            p("/tmp/fmu/resources")
        );
        assert_eq!(
            resource_dir("file:///tmp/fmu/resources/"),
            p("/tmp/fmu/resources/")
        );
        assert_eq!(resource_dir("file://localhost/tmp/x"), p("/tmp/x"));
        assert_eq!(resource_dir("file:/tmp/x"), p("/tmp/x"));
        assert_eq!(resource_dir("file:///tmp/a%20b/%C3%A9"), p("/tmp/a b/é"));
        assert_eq!(
            resource_dir("file:///C:/Users/x/resources"),
            p("C:/Users/x/resources")
        );
        assert_eq!(resource_dir("file:///C:"), p("C:"));
    }

    #[test]
    fn anything_else_is_refused() {
        for uri in [
            "",
            "/tmp/x",
            "http://host/x",
            "file://server/share/x",
            "file:relative/x",
            "file:///tmp/%zz",
            "file:///tmp/%4",
            "file:///tmp/%ff%fe",
        ] {
            assert_eq!(resource_dir(uri), None, "{uri}");
        }
    }
}
