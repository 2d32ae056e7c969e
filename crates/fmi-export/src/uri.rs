//! The FMI 2.0 `fmuResourceLocation`: a `file` URI (RFC 8089) of the FMU's resources
//! directory, turned into a local path. Accepted: `file:///abs/path` (empty authority),
//! `file://localhost/abs/path` and `file:/abs/path` (no authority), with percent-encoding;
//! anything else is an error with a message saying what was expected, which fmi2Instantiate
//! logs as a warning (these FMUs read no resources).
#![forbid(unsafe_code)]

/// The local directory a resource-location URI names.
pub fn file_uri_to_path(uri: &str) -> Result<String, String> {
    let expected = "expected a file URI such as file:///path/to/resources";
    let Some(colon) = uri.find(':') else {
        return Err(format!(
            "fmuResourceLocation `{uri}` is not a URI ({expected})"
        ));
    };
    let (scheme, rest) = (&uri[..colon], &uri[colon + 1..]);
    if !scheme.eq_ignore_ascii_case("file") {
        return Err(format!(
            "fmuResourceLocation `{uri}` has scheme `{scheme}` ({expected})"
        ));
    }
    let path = if let Some(after) = rest.strip_prefix("//") {
        // An authority: empty or localhost.
        let slash = after.find('/').unwrap_or(after.len());
        let host = &after[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!(
                "fmuResourceLocation `{uri}` names the remote host `{host}` ({expected})"
            ));
        }
        &after[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!(
            "fmuResourceLocation `{uri}` has no absolute path ({expected})"
        ));
    }
    let path = percent_decode(path).map_err(|e| format!("fmuResourceLocation `{uri}`: {e}"))?;
    if path.contains('\0') {
        return Err(format!(
            "fmuResourceLocation `{uri}` decodes to a path with NUL"
        ));
    }
    Ok(path)
}

fn percent_decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent-encoding at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "the decoded path is not UTF-8".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_or_three_slashes_and_localhost_give_the_same_path() {
        for uri in [
            "file:///tmp/fmu/resources",
            "file:/tmp/fmu/resources",
            "file://localhost/tmp/fmu/resources",
            "FILE:///tmp/fmu/resources",
        ] {
            assert_eq!(
                file_uri_to_path(uri).unwrap(),
                "/tmp/fmu/resources",
                "{uri}"
            );
        }
    }

    #[test]
    fn percent_encoding_is_decoded() {
        assert_eq!(
            file_uri_to_path("file:///tmp/my%20dir/%C3%BC/res%25").unwrap(),
            "/tmp/my dir/ü/res%"
        );
    }

    #[test]
    fn other_schemes_hosts_relative_paths_and_bad_escapes_are_refused_with_a_reason() {
        for (uri, why) in [
            ("http://example.org/res", "scheme `http`"),
            ("file://server/share/res", "remote host `server`"),
            ("file:relative/res", "no absolute path"),
            ("/tmp/res", "not a URI"),
            ("file:///tmp/a%2", "percent-encoding"),
            ("file:///tmp/a%zz", "percent-encoding"),
            ("file:///tmp/%00", "NUL"),
        ] {
            let e = file_uri_to_path(uri).unwrap_err();
            assert!(e.contains(why), "{uri}: {e}");
        }
    }
}
