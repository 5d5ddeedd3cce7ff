//! Where a glTF file's bytes come from: the GLB binary chunk, `data:` URIs, or files beside it.
//!
//! The gltf crate's own `import` resolves URIs however it likes; ours confines them to the glTF
//! file's folder: no absolute paths, no schemes, no `..`, and (after resolving symbolic links)
//! nothing outside the folder, unless the caller allows it.

use std::path::{Component, Path, PathBuf};

use base64::Engine;

/// Decodes `%XX` escapes (URIs in glTF are percent-encoded; raw spaces also occur and pass).
pub fn percent_decode(uri: &str) -> Result<String, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3).and_then(|h| std::str::from_utf8(h).ok());
            let byte = hex.and_then(|h| u8::from_str_radix(h, 16).ok());
            match byte {
                Some(b) => out.push(b),
                None => return Err(format!("URI '{uri}' has a malformed %-escape")),
            }
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("URI '{uri}' does not decode to UTF-8"))
}

/// The bytes of a `data:` URI (base64 only, as glTF uses).
pub fn data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let rest = &uri["data:".len()..];
    let (header, payload) = rest.split_once(',').ok_or("data URI has no ',' before its payload")?;
    if !header.ends_with(";base64") {
        let start: String = uri.chars().take(40).collect();
        return Err(format!("data URI '{start}…' is not base64-encoded"));
    }
    base64::engine::general_purpose::STANDARD
        .decode(payload.trim())
        .map_err(|e| format!("data URI is not valid base64: {e}"))
}

/// Resolves a relative URI against `folder`, refusing anything that leaves it unless `allow_outside`.
pub fn resolve(folder: &Path, uri: &str, allow_outside: bool) -> Result<PathBuf, String> {
    let decoded = percent_decode(uri)?;
    let has_scheme = decoded.split_once(':').is_some_and(|(scheme, _)| {
        !scheme.is_empty() && scheme.chars().all(|c| c.is_ascii_alphanumeric() || "+.-".contains(c))
    });
    let relative = Path::new(&decoded);
    if !allow_outside {
        if has_scheme || relative.is_absolute() || decoded.starts_with('/') || decoded.starts_with('\\') {
            return Err(format!(
                "URI '{uri}' is absolute; only files beside the glTF file may be read (allow with --allow-outside)"
            ));
        }
        if relative.components().any(|c| matches!(c, Component::ParentDir | Component::Prefix(_) | Component::RootDir))
        {
            return Err(format!(
                "URI '{uri}' leaves the glTF file's folder; only files beside it may be read (allow with --allow-outside)"
            ));
        }
    } else if has_scheme && !decoded.starts_with("file:") {
        return Err(format!("URI '{uri}' has a scheme halfway cannot read"));
    }
    let path = folder.join(decoded.strip_prefix("file://").unwrap_or(&decoded));
    // Symbolic links inside the folder must not lead out of it either.
    if !allow_outside
        && let (Ok(real), Ok(root)) = (path.canonicalize(), folder.canonicalize())
        && !real.starts_with(&root)
    {
        return Err(format!("URI '{uri}' resolves outside the glTF file's folder (through a link)"));
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_percent_escapes_and_keeps_raw_spaces() {
        assert_eq!(percent_decode("Normal%20Map.png").unwrap(), "Normal Map.png");
        assert_eq!(percent_decode("Box With Spaces.bin").unwrap(), "Box With Spaces.bin");
        assert!(percent_decode("bad%2").is_err());
    }

    #[test]
    fn refuses_escapes_from_the_folder() {
        let folder = Path::new("/tmp/x");
        assert!(resolve(folder, "../secret.bin", false).unwrap_err().contains("leaves"));
        assert!(resolve(folder, "a/%2e%2e/%2e%2e/b.bin", false).unwrap_err().contains("leaves"));
        assert!(resolve(folder, "/etc/passwd", false).unwrap_err().contains("absolute"));
        assert!(resolve(folder, "file:///etc/passwd", false).unwrap_err().contains("absolute"));
        assert!(resolve(folder, "https://example.invalid/a.bin", false).is_err());
        assert_eq!(resolve(folder, "sub/a.bin", false).unwrap(), folder.join("sub/a.bin"));
        assert!(resolve(folder, "../ok.bin", true).is_ok());
    }

    #[test]
    fn data_uris() {
        assert_eq!(data_uri("data:application/octet-stream;base64,AAEC").unwrap(), vec![0, 1, 2]);
        assert!(data_uri("data:application/octet-stream;base64,@@").is_err());
        assert!(data_uri("data:text/plain,hello").is_err());
    }
}
