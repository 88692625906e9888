//! What every end of a run spread over hosts checks the same way: the link's endpoint, a
//! host's name and the run's key (docs/hosts.md).

/// The longest host name, characters.
pub const MAX_HOST_NAME: usize = 32;

/// The longest key a key file may hold, bytes.
pub const MAX_KEY_BYTES: usize = 1024;

/// The name of the world's own host in a mission's placement.
pub const WORLD_HOST: &str = "world";

/// A Zenoh endpoint for the link between hosts: `tcp/` or `tls/`, an address (an IP
/// address or a host name) and a port in 1..=65535; the error says what was expected.
pub fn check_endpoint(endpoint: &str) -> Result<(), String> {
    const EXPECTED: &str = "expected tcp/ADDRESS:PORT or tls/ADDRESS:PORT (port 1 to 65535)";
    let refused = || format!("{EXPECTED}, found {endpoint:?}");
    let rest = endpoint
        .strip_prefix("tcp/")
        .or_else(|| endpoint.strip_prefix("tls/"))
        .ok_or_else(refused)?;
    let (address, port) = rest.rsplit_once(':').ok_or_else(refused)?;
    let address = address.trim_start_matches('[').trim_end_matches(']');
    let port_ok = port.parse::<u16>().is_ok_and(|p| p > 0);
    let address_ok = address.parse::<std::net::IpAddr>().is_ok()
        || (!address.is_empty()
            && address.len() <= 253
            && address
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '.'));
    if port_ok && address_ok {
        Ok(())
    } else {
        Err(refused())
    }
}

/// True for a host name: 1 to [`MAX_HOST_NAME`] letters, digits, `-` or `_`.
pub fn is_host_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_HOST_NAME
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// The key in the file `path`: its text without the final line break, 1 to
/// [`MAX_KEY_BYTES`] bytes.
pub fn read_key(path: &std::path::Path) -> Result<String, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let key = text.trim_end_matches(['\n', '\r']);
    if key.is_empty() || key.len() > MAX_KEY_BYTES {
        return Err(format!(
            "{} holds a key of {} bytes; expected 1 to {MAX_KEY_BYTES}",
            path.display(),
            key.len()
        ));
    }
    Ok(key.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_tcp_or_tls_with_an_address_and_a_port() {
        for good in [
            "tcp/127.0.0.1:7447",
            "tls/example.org:1",
            "tcp/[::1]:65535",
            "tcp/0.0.0.0:7447",
        ] {
            assert_eq!(check_endpoint(good), Ok(()), "{good}");
        }
        for bad in [
            "127.0.0.1:7447",
            "udp/127.0.0.1:7447",
            "tcp/127.0.0.1",
            "tcp/127.0.0.1:0",
            "tcp/127.0.0.1:65536",
            "tcp/:7447",
            "tcp/a b:7447",
        ] {
            assert!(check_endpoint(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn host_names_and_keys_have_their_bounds() {
        assert!(is_host_name("b"));
        assert!(is_host_name(&"x".repeat(MAX_HOST_NAME)));
        assert!(!is_host_name(&"x".repeat(MAX_HOST_NAME + 1)));
        assert!(!is_host_name(""));
        assert!(!is_host_name("a.b"));
        let dir = std::env::temp_dir().join(format!("uavsim-key-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, text: &str| {
            let path = dir.join(name);
            std::fs::write(&path, text).unwrap();
            path
        };
        assert_eq!(read_key(&write("k", "s3cret\n")), Ok("s3cret".to_string()));
        assert!(read_key(&write("empty", "\n")).is_err());
        assert!(read_key(&write("long", &"k".repeat(MAX_KEY_BYTES + 1))).is_err());
        assert!(read_key(&dir.join("missing")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
