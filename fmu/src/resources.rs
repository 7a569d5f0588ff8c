//! Parsing the `fmuResourceLocation` URI handed to `fmi2Instantiate`, and checking the resource
//! file names that parameters give.
//!
//! The URI → path conversion is one pure function, [`uri_to_path`], parameterised by the
//! [`PathStyle`] of the platform, so that both behaviours are unit-tested on every host; the
//! compiled FMU uses its own platform's style ([`PathStyle::NATIVE`]) through
//! [`resource_dir_from_uri`].

use std::path::{Path, PathBuf};

/// How a platform spells an absolute directory path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathStyle {
    /// Linux, macOS: `/abs/path`; a URI host other than `localhost` is rejected.
    Posix,
    /// Windows: a drive path `C:\dir` (from `file:///C:/dir`) or a UNC path
    /// `\\server\share\dir` (from `file://server/share/dir`).
    Windows,
}

impl PathStyle {
    /// The style of the platform this crate is compiled for.
    pub const NATIVE: PathStyle = if cfg!(windows) {
        PathStyle::Windows
    } else {
        PathStyle::Posix
    };
}

/// Turns a resource-location URI into a directory path of this platform ([`PathStyle::NATIVE`]).
///
/// `None` (a NULL pointer) is an error saying what the importer must pass; see [`uri_to_path`]
/// for the accepted forms.
pub fn resource_dir_from_uri(uri: Option<&str>) -> Result<PathBuf, String> {
    let uri = uri.ok_or_else(|| {
        "fmuResourceLocation is NULL: the importer must pass the URI of the unpacked FMU's \
         resources/ folder (file:///...)"
            .to_string()
    })?;
    uri_to_path(uri, PathStyle::NATIVE).map(PathBuf::from)
}

/// Turns a resource-location URI into the text of an absolute directory path in `style`.
///
/// Both styles decode percent-escapes (`%20`, UTF-8 sequences; plain paths too) and drop a
/// trailing slash (a root stays `/` or `C:\`). Every error message quotes the URI received.
///
/// - [`PathStyle::Posix`]: `file:///abs/path`, `file://localhost/abs/path`, `file:/abs/path`
///   and (as tools sometimes pass them) plain absolute paths `/abs/path`. Another host
///   (`file://server/…`), `file:relative` and other schemes are errors.
/// - [`PathStyle::Windows`]: `file:///C:/a%20b/res` → `C:\a b\res`, likewise
///   `file://localhost/C:/res`, `file:/C:/res` and the legacy `file:///C|/res`; drive letters
///   in either case, kept as given. A host names a UNC share: `file://server/share/res` →
///   `\\server\share\res` (also `file:////server/share/res`). Plain paths `C:\res`, `C:/res`,
///   `\\server\share`. Slashes become backslashes. A path without a drive letter or a share
///   (`file:///res`, `C:res`) is an error: Windows would resolve it against the current drive
///   or directory.
pub fn uri_to_path(uri: &str, style: PathStyle) -> Result<String, String> {
    let decode =
        |s: &str| percent_decode(s).map_err(|e| format!("fmuResourceLocation `{uri}`: {e}"));
    match style {
        PathStyle::Posix => {
            let rest = if let Some(r) = uri.strip_prefix("file://") {
                // Authority: empty or "localhost".
                let r = r.strip_prefix("localhost").unwrap_or(r);
                if !r.starts_with('/') {
                    return Err(format!(
                        "fmuResourceLocation `{uri}`: host `{}` not supported, only local files",
                        r.split('/').next().unwrap_or("")
                    ));
                }
                r
            } else if let Some(r) = uri.strip_prefix("file:") {
                if !r.starts_with('/') {
                    return Err(format!(
                        "fmuResourceLocation `{uri}`: expected an absolute path after `file:`"
                    ));
                }
                r
            } else if uri.starts_with('/') {
                uri
            } else {
                return Err(format!(
                    "fmuResourceLocation `{uri}`: expected a file: URI (file:///path/to/resources)"
                ));
            };
            let decoded = decode(rest)?;
            Ok(trim_trailing(&decoded, 1, '/').to_string())
        }
        PathStyle::Windows => {
            // `path` uses `/` or `\` as separators; `unc` says it is `server/share/...`.
            let (path, unc) = if let Some(r) = uri.strip_prefix("file://") {
                if let Some(r) = r.strip_prefix("//") {
                    (r, true) // file:////server/share
                } else if let Some(r) = r.strip_prefix('/') {
                    (r, false) // file:///C:/dir
                } else if let Some(r) = r
                    .strip_prefix("localhost")
                    .and_then(|r| r.strip_prefix('/'))
                {
                    (r, false) // file://localhost/C:/dir
                } else {
                    (r, true) // file://server/share
                }
            } else if let Some(r) = uri.strip_prefix("file:") {
                let Some(r) = r.strip_prefix('/') else {
                    return Err(format!(
                        "fmuResourceLocation `{uri}`: expected an absolute path after `file:` \
                         (file:///C:/path/to/resources)"
                    ));
                };
                (r, false)
            } else if let Some(r) = uri.strip_prefix(r"\\").or_else(|| uri.strip_prefix("//")) {
                (r, true) // plain UNC path
            } else if uri.contains(':') && !has_drive(uri) {
                return Err(format!(
                    "fmuResourceLocation `{uri}`: expected a file: URI (file:///C:/path/to/resources)"
                ));
            } else {
                (uri, false) // plain drive path
            };
            let decoded = decode(path)?.replace('/', "\\");
            if unc {
                let mut parts = decoded.splitn(3, '\\');
                let (server, share) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
                if server.is_empty() || share.is_empty() {
                    return Err(format!(
                        "fmuResourceLocation `{uri}`: a host names a UNC share: expected \
                         file://server/share/path"
                    ));
                }
                Ok(format!(r"\\{}", trim_trailing(&decoded, 0, '\\')))
            } else if has_drive(&decoded) {
                // `C|` is the legacy spelling of `C:` in file URIs (RFC 8089, appendix E.2.2).
                let mut path = format!("{}:{}", &decoded[..1], &decoded[2..]);
                if path.len() == 2 {
                    path.push('\\');
                }
                Ok(trim_trailing(&path, 3, '\\').to_string())
            } else {
                Err(format!(
                    "fmuResourceLocation `{uri}`: expected a drive letter (file:///C:/path) or a \
                     UNC share (file://server/share/path) on Windows"
                ))
            }
        }
    }
}

/// `C:`, `c:` or `C|` followed by the end or a separator.
fn has_drive(p: &str) -> bool {
    let b = p.as_bytes();
    b.len() >= 2
        && b[0].is_ascii_alphabetic()
        && (b[1] == b':' || b[1] == b'|')
        && (b.len() == 2 || b[2] == b'/' || b[2] == b'\\')
}

/// `s` without trailing `sep`s, but never shorter than `keep` bytes (the root: `/`, `C:\`).
fn trim_trailing(s: &str, keep: usize, sep: char) -> &str {
    let t = s.trim_end_matches(sep);
    if t.len() < keep {
        &s[..keep.min(s.len())]
    } else {
        t
    }
}

/// Checks a resource file name given by a parameter (`model_file`, `kinematics_file`): a
/// relative path inside `resources/`, the same on every platform. Empty names, `..`, absolute
/// paths, drive letters (`C:`) and backslashes (`dir\file`) are errors naming the parameter
/// and the value.
pub fn check_resource_name(param: &str, name: &str) -> Result<(), String> {
    if name.is_empty()
        || name.starts_with('/')
        || name.contains(['\\', ':'])
        || name.split('/').any(|seg| seg == "..")
    {
        return Err(format!(
            "parameter {param} = `{name}`: must name a file inside resources/ (a relative path \
             with `/` separators, no `..`)"
        ));
    }
    Ok(())
}

/// Reads the resource file `name` given by the parameter `param` from `dir` (the unpacked
/// FMU's `resources/` folder), after [`check_resource_name`]. Errors name the parameter and
/// the file.
pub fn read_resource(dir: &Path, param: &str, name: &str) -> Result<String, String> {
    check_resource_name(param, name)?;
    let path = dir.join(name);
    std::fs::read_to_string(&path)
        .map_err(|e| format!("parameter {param}: cannot read {}: {e}", path.display()))
}

fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent-escape at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "percent-escapes do not decode to UTF-8".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn posix(uri: &str) -> String {
        uri_to_path(uri, PathStyle::Posix).unwrap()
    }

    fn win(uri: &str) -> String {
        uri_to_path(uri, PathStyle::Windows).unwrap()
    }

    fn win_err(uri: &str) -> String {
        uri_to_path(uri, PathStyle::Windows).unwrap_err()
    }

    #[test]
    fn accepted_forms() {
        assert_eq!(posix("file:///tmp/fmu/resources"), "/tmp/fmu/resources");
        assert_eq!(posix("file:///tmp/fmu/resources/"), "/tmp/fmu/resources");
        assert_eq!(posix("file:/tmp/fmu/resources/"), "/tmp/fmu/resources");
        assert_eq!(posix("file://localhost/tmp/x"), "/tmp/x");
        assert_eq!(posix("file:///tmp/my%20fmu/res%C3%A9"), "/tmp/my fmu/resé");
        assert_eq!(posix("/plain/path/"), "/plain/path");
        assert_eq!(posix("file:///"), "/");
        assert_eq!(posix("file:////"), "/");
    }

    #[test]
    fn rejected_forms_say_why() {
        let e = resource_dir_from_uri(None).unwrap_err();
        assert!(e.contains("NULL"), "{e}");
        for style in [PathStyle::Posix, PathStyle::Windows] {
            let e = uri_to_path("http://x/y", style).unwrap_err();
            assert!(e.contains("http://x/y"), "{style:?}: {e}");
            let e = uri_to_path("file:///C:/a%2", style).unwrap_err();
            assert!(e.contains("percent"), "{style:?}: {e}");
            let e = uri_to_path("file:///C:/%FF", style).unwrap_err();
            assert!(e.contains("UTF-8"), "{style:?}: {e}");
            assert!(uri_to_path("file:relative", style).is_err(), "{style:?}");
            assert!(uri_to_path("relative/path", style).is_err(), "{style:?}");
            assert!(uri_to_path("", style).is_err(), "{style:?}");
        }
        let e = uri_to_path("file://server/share", PathStyle::Posix).unwrap_err();
        assert!(e.contains("server"), "{e}");
    }

    #[test]
    fn windows_drive_uris_become_drive_paths() {
        assert_eq!(win("file:///C:/a%20b/res"), r"C:\a b\res");
        assert_eq!(win("file:///C:/a%20b/res/"), r"C:\a b\res");
        assert_eq!(win("file:/C:/res"), r"C:\res");
        assert_eq!(win("file://localhost/C:/res"), r"C:\res");
        assert_eq!(win("file:///c:/res"), r"c:\res");
        assert_eq!(
            win("file:///z:/tmp/fmuz/resources"),
            r"z:\tmp\fmuz\resources"
        );
        assert_eq!(
            win("file:///Z:/tmp/fmuz/resources"),
            r"Z:\tmp\fmuz\resources"
        );
        assert_eq!(win("file:///C|/res"), r"C:\res");
        assert_eq!(win("file:///D:/r%C3%A9s"), r"D:\rés");
        assert_eq!(win("file:///C:/"), r"C:\");
        assert_eq!(win("file:///C:"), r"C:\");
        // Plain paths, as some tools pass them.
        assert_eq!(
            win(r"C:\Users\me\fmu\resources\"),
            r"C:\Users\me\fmu\resources"
        );
        assert_eq!(win("C:/Users/me/res"), r"C:\Users\me\res");
    }

    #[test]
    fn windows_host_uris_become_unc_paths() {
        assert_eq!(win("file://server/share/res"), r"\\server\share\res");
        assert_eq!(win("file://server/share/res/"), r"\\server\share\res");
        assert_eq!(win("file://server/share"), r"\\server\share");
        assert_eq!(
            win("file:////server/share/my%20res"),
            r"\\server\share\my res"
        );
        assert_eq!(win(r"\\server\share\res"), r"\\server\share\res");
        assert!(win_err("file://server").contains("UNC"));
        assert!(win_err("file://server/").contains("UNC"));
    }

    #[test]
    fn windows_paths_without_drive_or_share_are_rejected() {
        for uri in [
            "file:///tmp/x",
            "file:///",
            "/tmp/x",
            "C:res",
            "file:///C:res",
            "file:///CD:/x",
        ] {
            let e = win_err(uri);
            assert!(e.contains(uri), "{uri}: {e}");
        }
        assert!(win_err("file:///tmp/x").contains("drive letter"));
    }

    #[test]
    fn native_style_matches_the_target() {
        assert_eq!(PathStyle::NATIVE == PathStyle::Windows, cfg!(windows));
        let uri = if cfg!(windows) {
            "file:///C:/x%20y"
        } else {
            "file:///x%20y"
        };
        let want = if cfg!(windows) { r"C:\x y" } else { "/x y" };
        assert_eq!(
            resource_dir_from_uri(Some(uri)).unwrap(),
            PathBuf::from(want)
        );
    }

    #[test]
    fn resource_names_stay_inside_resources() {
        for ok in ["kinematics.toml", "models/m.json", "a..b.json"] {
            assert!(check_resource_name("model_file", ok).is_ok(), "{ok}");
        }
        for bad in [
            "",
            "/etc/passwd",
            "../x",
            "a/../../x",
            r"C:\x",
            "C:x",
            r"sub\x",
            "..",
        ] {
            let e = check_resource_name("model_file", bad).unwrap_err();
            assert!(
                e.contains("model_file") && e.contains(&format!("`{bad}`")),
                "{e}"
            );
        }
    }
}
