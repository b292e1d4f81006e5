//! Resolving a glTF `uri`: `data:` URIs inline, relative paths confined to the asset's folder
//! unless the user allows otherwise. No network schemes, ever.

use std::path::{Component, Path, PathBuf};

/// What a URI points at.
#[derive(Debug, PartialEq)]
pub enum Resolved {
    Data(Vec<u8>),
    File(PathBuf),
}

pub fn resolve(uri: &str, base_dir: &Path, allow_outside: bool) -> Result<Resolved, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (meta, payload) = rest.split_once(',').ok_or("malformed data URI (no ',')")?;
        if !meta.ends_with(";base64") {
            return Err("data URI is not base64-encoded".into());
        }
        return base64::decode(payload)
            .map(Resolved::Data)
            .map_err(|e| format!("bad base64 in data URI: {e}"));
    }
    if let Some((scheme, _)) = uri.split_once(':') {
        // A one-letter "scheme" is a Windows drive letter: an absolute path.
        if scheme.len() > 1
            && scheme
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        {
            return Err(format!(
                "URI scheme '{scheme}:' is not supported (only relative paths and data: URIs)"
            ));
        }
    }
    let decoded = percent_encoding::percent_decode_str(uri)
        .decode_utf8()
        .map_err(|_| "URI is not valid UTF-8 once percent-decoded".to_string())?;
    let relative = Path::new(decoded.as_ref());
    let absolute = relative.is_absolute()
        || decoded.starts_with('/')
        || decoded.starts_with('\\')
        || decoded.get(1..2) == Some(":");
    let mut depth = 0i32;
    let mut escapes = false;
    for c in relative.components() {
        match c {
            Component::ParentDir => {
                depth -= 1;
                escapes |= depth < 0;
            }
            Component::Normal(_) => depth += 1,
            _ => {}
        }
    }
    if (absolute || escapes) && !allow_outside {
        return Err(format!(
            "'{decoded}' points outside the asset's folder; pass --allow-outside to permit it"
        ));
    }
    Ok(Resolved::File(if absolute {
        relative.to_path_buf()
    } else {
        base_dir.join(relative)
    }))
}

/// Check that `path` (a [`Resolved::File`] from [`resolve`]) really lies inside `base_dir` once
/// symbolic links are followed: a link inside the folder may point anywhere. Only called when
/// outside files are not allowed. A file that does not exist passes (reading it fails later,
/// with its own message).
pub fn check_confined(path: &Path, base_dir: &Path) -> Result<(), String> {
    let Ok(real) = path.canonicalize() else {
        return Ok(());
    };
    let base = if base_dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        base_dir
    };
    let base = base
        .canonicalize()
        .map_err(|e| format!("cannot resolve the asset's folder {}: {e}", base.display()))?;
    if real.starts_with(&base) {
        Ok(())
    } else {
        Err(format!(
            "'{}' is a link to {}, outside the asset's folder; pass --allow-outside to permit it",
            path.display(),
            real.display()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confines_paths_to_the_folder() {
        let base = Path::new("/assets/fox");
        assert_eq!(
            resolve("tex/a%20b.png", base, false),
            Ok(Resolved::File("/assets/fox/tex/a b.png".into()))
        );
        assert_eq!(
            resolve("a/../b.bin", base, false),
            Ok(Resolved::File("/assets/fox/a/../b.bin".into()))
        );
        for bad in [
            "../secret.bin",
            "a/../../b.bin",
            "/etc/passwd",
            "http://x/y.bin",
            "file:///etc/passwd",
            "C:/x.bin",
            "%2e%2e/x.bin",
        ] {
            assert!(resolve(bad, base, false).is_err(), "{bad} accepted");
        }
        assert!(resolve("../ok.bin", base, true).is_ok());
        assert!(resolve("http://x/y.bin", base, true).is_err());
    }

    #[cfg(unix)]
    #[test]
    fn a_link_out_of_the_folder_is_refused() {
        let outside = tempfile::tempdir().unwrap();
        std::fs::write(outside.path().join("secret.bin"), b"x").unwrap();
        let base = tempfile::tempdir().unwrap();
        std::os::unix::fs::symlink(
            outside.path().join("secret.bin"),
            base.path().join("link.bin"),
        )
        .unwrap();
        std::fs::write(base.path().join("real.bin"), b"x").unwrap();
        let e = check_confined(&base.path().join("link.bin"), base.path()).unwrap_err();
        assert!(e.contains("outside the asset's folder"), "{e}");
        assert!(check_confined(&base.path().join("real.bin"), base.path()).is_ok());
        assert!(check_confined(&base.path().join("missing.bin"), base.path()).is_ok());
    }

    #[test]
    fn decodes_data_uris() {
        assert_eq!(
            resolve(
                "data:application/octet-stream;base64,AAEC",
                Path::new("."),
                false
            ),
            Ok(Resolved::Data(vec![0, 1, 2]))
        );
        assert!(resolve("data:application/octet-stream,xyz", Path::new("."), false).is_err());
    }
}
