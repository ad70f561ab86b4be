//! `dynlift serve`: the local web app (page and JSON API, docs/API.md).

use dynlift::serve::{serve, ServeConfig};
use std::net::{IpAddr, SocketAddr};

/// Arguments of `dynlift serve`.
#[derive(clap::Args, Debug)]
pub struct ServeArgs {
    /// TCP port to listen on (0: any free port).
    #[arg(long, default_value_t = 8080)]
    port: u16,
    /// Address to listen on. Anything but a loopback address exposes the app to the network.
    #[arg(long, default_value = "127.0.0.1")]
    host: IpAddr,
    /// Open the page in the default browser (xdg-open / open).
    #[arg(long)]
    open: bool,
    /// Searches (percentile, capable, predict) running at once; a request beyond that waits
    /// (at most 8 waiting, each at most 10 s), then gets 503 (1–64).
    #[arg(long, default_value_t = 2)]
    max_solves: usize,
    /// Long searches (max-weight, the HTML report, a trial's analysis) running at once,
    /// beside the others; a request beyond that waits as for --max-solves, then gets 503
    /// (1–64).
    #[arg(long, default_value_t = 1)]
    max_long_searches: usize,
}

pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    if !(1..=64).contains(&args.max_solves) {
        return Err(dynlift::error::Error::input(
            "--max-solves",
            "max_solves",
            format!("{} is outside the allowed range 1–64", args.max_solves),
        )
        .into());
    }
    if !(1..=64).contains(&args.max_long_searches) {
        return Err(dynlift::error::Error::input(
            "--max-long-searches",
            "max_long_searches",
            format!(
                "{} is outside the allowed range 1–64",
                args.max_long_searches
            ),
        )
        .into());
    }
    if !args.host.is_loopback() {
        eprintln!(
            "warning: listening on {}: anyone who can reach this machine can use the app \
             (it has no authentication); the default, 127.0.0.1, is this machine only",
            args.host
        );
    }
    let config = ServeConfig {
        max_concurrent_solves: args.max_solves,
        max_concurrent_long_searches: args.max_long_searches,
        loopback_only: args.host.is_loopback(),
        ..ServeConfig::default()
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .worker_threads(2)
        .build()?;
    runtime.block_on(async move {
        let addr = SocketAddr::new(args.host, args.port);
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| anyhow::anyhow!("--host/--port: cannot listen on {addr}: {e}"))?;
        let url = page_url(listener.local_addr()?);
        eprintln!("dynlift serve: open {url} (Ctrl-C stops)");
        if args.open {
            open_browser(&url);
        }
        serve(listener, config).await?;
        Ok(())
    })
}

/// The page's address on this machine for a server listening on `local`: an unspecified
/// address (`0.0.0.0`, `::`) is reached through the loopback of its own family (`127.0.0.1`,
/// `[::1]`), an IPv6 address is bracketed.
fn page_url(local: SocketAddr) -> String {
    let ip = match local.ip() {
        IpAddr::V4(ip) if ip.is_unspecified() => IpAddr::V4(std::net::Ipv4Addr::LOCALHOST),
        IpAddr::V6(ip) if ip.is_unspecified() => IpAddr::V6(std::net::Ipv6Addr::LOCALHOST),
        ip => ip,
    };
    // `SocketAddr`'s own display brackets an IPv6 address.
    format!("http://{}/", SocketAddr::new(ip, local.port()))
}

/// Start the desktop's browser on `url`; a failure is only reported.
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    if let Err(e) = std::process::Command::new(opener).arg(url).spawn() {
        eprintln!("--open: could not start {opener} ({e}); open {url} by hand");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_url_is_reachable_for_every_listen_address() {
        let url = |a: &str| page_url(a.parse().unwrap());
        assert_eq!(url("127.0.0.1:8080"), "http://127.0.0.1:8080/");
        assert_eq!(url("0.0.0.0:8080"), "http://127.0.0.1:8080/");
        assert_eq!(url("[::1]:8080"), "http://[::1]:8080/");
        // Was `http://[127.0.0.1]:8080/`, not a URL a browser opens.
        assert_eq!(url("[::]:8080"), "http://[::1]:8080/");
        assert_eq!(url("[fe80::1]:9000"), "http://[fe80::1]:9000/");
    }
}
