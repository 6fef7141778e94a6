//! The page's bounds, as pure functions of their inputs and an injected time: which origins and
//! hosts are served, each client's rate limit, and the one demonstrator at a time.

/// Whether a request's `Host` header names this server: `localhost` or an IP literal with the
/// listening port, or one of `names` (`host` or `host:port`, as given with `--origin`). A name
/// that is neither is refused, so that a page on another site cannot reach this one by pointing
/// its own name at 127.0.0.1 (DNS rebinding).
pub fn host_allowed(host: &str, port: u16, names: &[String]) -> bool {
    let host = host.trim().to_ascii_lowercase();
    if names.iter().any(|n| {
        let n = n.to_ascii_lowercase();
        n == host || format!("{n}:{port}") == host
    }) {
        return true;
    }
    let Some((name, p)) = split_port(&host) else {
        return false;
    };
    p == port && (name == "localhost" || name.parse::<std::net::IpAddr>().is_ok())
}

/// Whether a WebSocket's `Origin` is this server's own page: `http://` and a host that
/// [`host_allowed`] accepts. A request without an `Origin` is not from a browser's page (a
/// browser always sends one with a WebSocket) and is accepted; `null` and every other site are
/// refused.
pub fn origin_allowed(origin: Option<&str>, port: u16, names: &[String]) -> bool {
    match origin {
        None => true,
        Some(o) => o
            .trim()
            .strip_prefix("http://")
            .is_some_and(|host| !host.contains('/') && host_allowed(host, port, names)),
    }
}

/// `name:port` split at the port (`[v6]:port` without the brackets); `None` without a port.
fn split_port(host: &str) -> Option<(&str, u16)> {
    let (name, port) = host.rsplit_once(':')?;
    let port = port.parse().ok()?;
    let name = match name.strip_prefix('[') {
        Some(v6) => v6.strip_suffix(']')?,
        None if name.contains(':') => return None,
        None => name,
    };
    Some((name, port))
}

/// A token bucket: `rate` per second on average, `burst` at once; time in ns, injected.
#[derive(Debug, Clone)]
pub struct Bucket {
    rate: f64,
    burst: f64,
    tokens: f64,
    at_ns: u64,
}

impl Bucket {
    /// A full bucket at time `now_ns`.
    pub fn new(rate: f64, burst: f64, now_ns: u64) -> Self {
        Self {
            rate,
            burst,
            tokens: burst,
            at_ns: now_ns,
        }
    }

    /// Takes `n` tokens at `now_ns` if there are that many; otherwise takes none.
    pub fn take(&mut self, n: f64, now_ns: u64) -> bool {
        let dt = now_ns.saturating_sub(self.at_ns) as f64 * 1e-9;
        self.at_ns = self.at_ns.max(now_ns);
        self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        if self.tokens >= n {
            self.tokens -= n;
            true
        } else {
            false
        }
    }
}

/// A client's role on the page.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Its pointer is the demonstration.
    Demonstrator,
    /// It sees everything and may command, but its pointer is not sent.
    Watcher,
}

/// The one demonstrator: taken by the first client that draws while it is free, held until
/// that client leaves or has not drawn for `idle_ns`.
#[derive(Debug, Clone)]
pub struct Slot {
    owner: Option<(u64, u64)>,
    idle_ns: u64,
}

impl Slot {
    /// A free slot that an owner loses after `idle_ns` without drawing.
    pub fn new(idle_ns: u64) -> Self {
        Self {
            owner: None,
            idle_ns,
        }
    }

    /// Client `id` draws at `now_ns`: its role, taking the slot if it is free or its owner idle.
    pub fn draw(&mut self, id: u64, now_ns: u64) -> Role {
        match self.owner {
            Some((owner, last)) if owner != id && now_ns.saturating_sub(last) <= self.idle_ns => {
                Role::Watcher
            }
            _ => {
                self.owner = Some((id, now_ns));
                Role::Demonstrator
            }
        }
    }

    /// The role client `id` has at `now_ns` without drawing.
    pub fn role(&self, id: u64, now_ns: u64) -> Role {
        match self.owner {
            Some((owner, _)) if owner == id => Role::Demonstrator,
            Some((_, last)) if now_ns.saturating_sub(last) <= self.idle_ns => Role::Watcher,
            _ => Role::Demonstrator,
        }
    }

    /// Client `id` left: the slot is free if it held it.
    pub fn leave(&mut self, id: u64) {
        if self.owner.is_some_and(|(owner, _)| owner == id) {
            self.owner = None;
        }
    }

    /// The client holding the slot at `now_ns`.
    pub fn owner(&self, now_ns: u64) -> Option<u64> {
        self.owner
            .filter(|&(_, last)| now_ns.saturating_sub(last) <= self.idle_ns)
            .map(|(id, _)| id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u64 = 1_000_000_000;

    #[test]
    fn only_this_servers_own_names_are_hosts_and_origins() {
        let names = vec!["arm.lab".to_owned()];
        for ok in [
            "127.0.0.1:8040",
            "localhost:8040",
            "[::1]:8040",
            "10.1.2.3:8040",
        ] {
            assert!(host_allowed(ok, 8040, &[]), "{ok}");
            assert!(
                origin_allowed(Some(&format!("http://{ok}")), 8040, &[]),
                "{ok}"
            );
        }
        for bad in [
            "127.0.0.1:8041",
            "evil.example:8040",
            "127.0.0.1",
            "::1:8040",
            "",
        ] {
            assert!(!host_allowed(bad, 8040, &[]), "{bad}");
        }
        assert!(host_allowed("arm.lab", 8040, &names));
        assert!(host_allowed("ARM.lab:8040", 8040, &names));
        assert!(origin_allowed(Some("http://arm.lab:8040"), 8040, &names));
        assert!(origin_allowed(None, 8040, &[]));
        for bad in [
            "null",
            "http://evil.example:8040",
            "https://127.0.0.1:8040",
            "http://127.0.0.1:8040/x",
            "file://",
        ] {
            assert!(!origin_allowed(Some(bad), 8040, &names), "{bad}");
        }
    }

    #[test]
    fn a_bucket_refills_at_its_rate_up_to_its_burst() {
        let mut b = Bucket::new(100.0, 10.0, 0);
        assert!((0..10).all(|_| b.take(1.0, 0)));
        assert!(!b.take(1.0, 0));
        // 50 ms at 100/s: five more.
        assert_eq!((0..8).filter(|_| b.take(1.0, S / 20)).count(), 5);
        // A long quiet time fills it to the burst only.
        assert_eq!((0..20).filter(|_| b.take(1.0, 100 * S)).count(), 10);
        // A take larger than the tokens takes none.
        let mut b = Bucket::new(1.0, 4.0, 0);
        assert!(!b.take(5.0, 0));
        assert!(b.take(4.0, 0));
    }

    #[test]
    fn one_demonstrator_at_a_time_until_it_leaves_or_idles() {
        let mut slot = Slot::new(10 * S);
        assert_eq!(slot.role(1, 0), Role::Demonstrator);
        assert_eq!(slot.draw(1, 0), Role::Demonstrator);
        assert_eq!(slot.draw(2, S), Role::Watcher);
        assert_eq!(slot.role(2, S), Role::Watcher);
        assert_eq!(slot.draw(1, 5 * S), Role::Demonstrator);
        assert_eq!(slot.owner(5 * S), Some(1));
        // Idle for more than 10 s: another may take it.
        assert_eq!(slot.draw(2, 16 * S), Role::Demonstrator);
        assert_eq!(slot.draw(1, 17 * S), Role::Watcher);
        // Its owner leaves: free at once.
        slot.leave(1);
        assert_eq!(slot.owner(17 * S), Some(2));
        slot.leave(2);
        assert_eq!(slot.owner(17 * S), None);
        assert_eq!(slot.draw(1, 17 * S), Role::Demonstrator);
    }
}
