//! [`IpNet`]: an IP network of an allowlist (who may send control datagrams), parsed from
//! `a.b.c.d/n`, `x::y/n` or a bare address.

use core::net::IpAddr;

/// An IP network: an address and a prefix length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IpNet {
    addr: IpAddr,
    prefix: u8,
}

impl IpNet {
    /// Parses `a.b.c.d/n`, `x::y/n`, or a bare address (a single host).
    pub fn parse(text: &str) -> Result<Self, String> {
        let (addr, prefix) = match text.split_once('/') {
            Some((a, p)) => (a, Some(p)),
            None => (text, None),
        };
        let addr: IpAddr = addr
            .trim()
            .parse()
            .map_err(|_| format!("`{text}` is not an IP address or network"))?;
        let max = if addr.is_ipv4() { 32 } else { 128 };
        let prefix = match prefix {
            Some(p) => p
                .trim()
                .parse::<u8>()
                .ok()
                .filter(|p| *p <= max)
                .ok_or_else(|| format!("`{text}`: prefix must be 0..={max}"))?,
            None => max,
        };
        Ok(Self { addr, prefix })
    }

    /// Whether `ip` is in the network (an IPv4-mapped IPv6 address counts as IPv4).
    pub fn contains(&self, ip: IpAddr) -> bool {
        let ip = match ip {
            IpAddr::V6(v6) => v6.to_ipv4_mapped().map(IpAddr::V4).unwrap_or(ip),
            v4 => v4,
        };
        match (self.addr, ip) {
            (IpAddr::V4(net), IpAddr::V4(ip)) => {
                let mask = u32::MAX
                    .checked_shl(32 - u32::from(self.prefix))
                    .unwrap_or(0);
                u32::from(net) & mask == u32::from(ip) & mask
            }
            (IpAddr::V6(net), IpAddr::V6(ip)) => {
                let mask = u128::MAX
                    .checked_shl(128 - u32::from(self.prefix))
                    .unwrap_or(0);
                u128::from(net) & mask == u128::from(ip) & mask
            }
            _ => false,
        }
    }

    /// Whether every address of the network is a loopback address.
    pub fn is_loopback(&self) -> bool {
        match self.addr {
            IpAddr::V4(net) => self.prefix >= 8 && net.octets()[0] == 127,
            IpAddr::V6(net) => match net.to_ipv4_mapped() {
                Some(v4) => self.prefix >= 104 && v4.octets()[0] == 127,
                None => self.prefix == 128 && net.is_loopback(),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn networks() {
        let n = IpNet::parse("127.0.0.0/8").unwrap();
        assert!(n.contains("127.1.2.3".parse().unwrap()));
        assert!(n.contains("::ffff:127.0.0.1".parse().unwrap()));
        assert!(!n.contains("10.0.0.1".parse().unwrap()));
        assert!(!n.contains("::1".parse().unwrap()));
        let h = IpNet::parse("::1").unwrap();
        assert!(h.contains("::1".parse().unwrap()));
        assert!(
            IpNet::parse("0.0.0.0/0")
                .unwrap()
                .contains("8.8.8.8".parse().unwrap())
        );
        assert!(IpNet::parse("1.2.3.4/33").is_err());
        assert!(IpNet::parse("nonsense").is_err());
    }

    #[test]
    fn loopback_networks() {
        for net in [
            "127.0.0.0/8",
            "127.0.0.1",
            "::1",
            "::1/128",
            "::ffff:127.0.0.0/104",
        ] {
            assert!(IpNet::parse(net).unwrap().is_loopback(), "{net}");
        }
        for net in [
            "0.0.0.0/0",
            "126.0.0.0/7",
            "10.0.0.1",
            "::/0",
            "::1/127",
            "::ffff:0:0/96",
        ] {
            assert!(!IpNet::parse(net).unwrap().is_loopback(), "{net}");
        }
    }
}
