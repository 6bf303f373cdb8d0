//! `strata serve`: a local web page that runs either model and shows it growing
//! (docs/serve.md). The page is served from the binary. Its form is built from the key
//! registry, and its run files go through the same validation as `strata run`'s. The run is
//! watched live ([`session`]), and a save writes the folder `strata run` writes.
//!
//! Safe as a local server: it listens on the loopback unless told otherwise; it answers
//! only requests whose `Host` (and `Origin`, when there is one) is its own, which defeats
//! DNS rebinding; every request that changes anything carries the token the page was
//! served with; bodies are bounded; saves go under the runs folder, by a plain name; and
//! there are at most as many runs at once as cores.

mod session;

use std::collections::HashMap;
use std::io::{Cursor, Read};
use std::net::{IpAddr, SocketAddr};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{anyhow, Context, Result};
use serde_json::{json, Value};
use strata_files::config::{ConfigError, RunConfig};
use strata_files::keys::{Key, SECTIONS};
use tiny_http::{Header, Method, Request, Response, Server, StatusCode};

use crate::interrupt::Cancel;
use crate::progress::Progress;
use crate::run::{memory_budget, run_watched, Settings, Watch};
use session::{Command, Session};

/// The page, with its script and style.
const PAGE: &str = include_str!("page.html");
/// Largest request body read: a run file is a few hundred bytes.
pub const MAX_BODY: usize = 64 * 1024;
/// Longest name of a saved run.
const MAX_NAME: usize = 64;

/// What `strata serve` is asked to do.
pub struct ServeSettings {
    pub host: IpAddr,
    /// 0: a free port.
    pub port: u16,
    /// The run file that fills the form, with the name it was read from.
    pub initial: Option<(String, String)>,
    /// Where saves go.
    pub runs: PathBuf,
    /// How long a run goes on with no page watching it.
    pub grace: Duration,
}

/// The server's state, shared by the threads that answer requests.
struct Served {
    /// The `Host` values it answers to, and its port.
    hosts: Vec<String>,
    port: u16,
    token: String,
    settings: ServeSettings,
    sessions: Mutex<HashMap<u64, Arc<Session>>>,
    next: Mutex<u64>,
    /// Most runs at once.
    most: usize,
    /// Cancelled by Ctrl-C; saves are written as an interrupted `strata run` writes them.
    cancel: Cancel,
}

/// Serves the page until `cancel` (Ctrl-C); `ready` is told the address first.
pub fn serve(settings: ServeSettings, cancel: &Cancel, ready: impl FnOnce(&str)) -> Result<()> {
    let server = Server::http(SocketAddr::new(settings.host, settings.port))
        .map_err(|e| anyhow!("cannot listen on {}:{}: {e}", settings.host, settings.port))?;
    let port = server
        .server_addr()
        .to_ip()
        .map(|a| a.port())
        .context("the server has no address")?;
    let mut hosts = vec![format!("{}:{port}", host_name(settings.host))];
    if settings.host.is_loopback() {
        hosts.push(format!("localhost:{port}"));
    }
    let served = Arc::new(Served {
        hosts,
        port,
        token: token(),
        settings,
        sessions: Mutex::new(HashMap::new()),
        next: Mutex::new(1),
        most: std::thread::available_parallelism().map_or(1, |n| n.get()),
        cancel: cancel.clone(),
    });
    ready(&format!("http://{}/", served.hosts[0]));
    let reaper = Arc::clone(&served);
    std::thread::spawn(move || loop {
        std::thread::sleep(Duration::from_millis(250));
        reaper.reap();
    });
    while !cancel.is_cancelled() {
        match server.recv_timeout(Duration::from_millis(100)) {
            Ok(Some(request)) => {
                let served = Arc::clone(&served);
                std::thread::spawn(move || served.answer(request));
            }
            Ok(None) => {}
            Err(e) => return Err(anyhow!("the server failed: {e}")),
        }
    }
    for session in served.sessions().values() {
        session.stop();
    }
    Ok(())
}

/// An address as a `Host` header names it (IPv6 in brackets).
fn host_name(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => format!("[{v6}]"),
    }
}

/// 128 random bits, as hex, from the system's source.
fn token() -> String {
    let mut bytes = [0u8; 16];
    if let Ok(mut random) = std::fs::File::open("/dev/urandom") {
        let _ = random.read_exact(&mut bytes);
    }
    if bytes == [0; 16] {
        // No system source: the clock and the process, which a page elsewhere cannot know.
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        bytes = (nanos ^ (u128::from(std::process::id()) << 64)).to_le_bytes();
    }
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// An answer: a status and a body of some type.
struct Answer {
    status: u16,
    kind: &'static str,
    body: Vec<u8>,
}

impl Answer {
    fn json(status: u16, value: Value) -> Answer {
        Answer {
            status,
            kind: "application/json",
            body: value.to_string().into_bytes(),
        }
    }

    fn refused(status: u16, message: impl Into<String>) -> Answer {
        Answer::json(status, json!({ "error": message.into() }))
    }
}

/// A named save: a plain file name (letters, digits, `.`, `-`, `_`, not starting with a
/// dot), so that it is a folder of the runs folder and nothing else.
fn plain_name(name: &str) -> Result<&str, String> {
    let name = name.trim();
    let plain = !name.is_empty()
        && name.len() <= MAX_NAME
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_'));
    if plain {
        Ok(name)
    } else {
        Err(format!(
            "{name:?}: a save's name is a file name of letters, digits, '.', '-' and '_' (up \
             to {MAX_NAME}, not starting with '.')"
        ))
    }
}

impl Served {
    fn sessions(&self) -> std::sync::MutexGuard<'_, HashMap<u64, Arc<Session>>> {
        self.sessions.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Stops the runs no page has watched for the grace period, and forgets those over.
    fn reap(&self) {
        let grace = self.settings.grace;
        self.sessions().retain(|_, s| {
            if s.abandoned(grace) {
                s.stop();
            }
            !(s.is_over() && s.abandoned(grace))
        });
    }

    /// Answers `request` (on a thread of its own).
    fn answer(&self, mut request: Request) {
        if let Err(refusal) = self.admit(&request) {
            respond(request, refusal);
            return;
        }
        let url = request.url().to_string();
        let (path, query) = url.split_once('?').unwrap_or((&url, ""));
        let query: HashMap<&str, &str> = query
            .split('&')
            .filter_map(|pair| pair.split_once('='))
            .collect();
        let session = || -> Result<Arc<Session>, Answer> {
            let id: u64 = query
                .get("session")
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| Answer::refused(400, "no session given"))?;
            self.sessions()
                .get(&id)
                .cloned()
                .ok_or_else(|| Answer::refused(404, format!("no run {id}")))
        };
        if request.method() == &Method::Get && path == "/api/events" {
            match session() {
                Ok(session) => {
                    // The headers, then each event written and flushed as it comes, the
                    // body ending with the connection (tiny_http's chunked writer would
                    // hold events back until it had 8 kB).
                    let headers = vec![
                        header("Content-Type", "text/event-stream"),
                        header("Cache-Control", "no-store"),
                    ];
                    let response =
                        Response::new(StatusCode(200), headers, std::io::empty(), Some(0), None);
                    let mut stream = request.upgrade("sse", response);
                    let mut events = session.events();
                    let _ = events.send_to(&mut stream);
                }
                Err(refusal) => respond(request, refusal),
            }
            return;
        }
        let body = match read_body(&mut request) {
            Ok(body) => body,
            Err(refusal) => {
                respond(request, refusal);
                return;
            }
        };
        let answer = match (request.method(), path) {
            (Method::Get, "/") => Answer {
                status: 200,
                kind: "text/html; charset=utf-8",
                body: PAGE.replace("{{TOKEN}}", &self.token).into_bytes(),
            },
            (Method::Get, "/api/keys") => self.keys(),
            (Method::Get, "/favicon.ico") => Answer {
                status: 204,
                kind: "image/x-icon",
                body: Vec::new(),
            },
            (Method::Get, "/api/frame") => match session() {
                Ok(session) => match session.frame() {
                    Some(png) => Answer {
                        status: 200,
                        kind: "image/png",
                        body: png.as_ref().clone(),
                    },
                    None => Answer::refused(404, "no frame yet"),
                },
                Err(refusal) => refusal,
            },
            (Method::Post, "/api/check") => match parse(&body) {
                Ok(config) => Answer::json(
                    200,
                    json!({ "ok": true, "resolved": config.to_toml_string() }),
                ),
                Err(e) => config_refusal(&e),
            },
            (Method::Post, "/api/load") => load_folder(&body),
            (Method::Post, "/api/start") => match speed(&query) {
                Ok(speed) => {
                    let file = header_value(&request, "X-Strata-File");
                    self.start(&body, file.as_deref().unwrap_or("the page"), speed)
                }
                Err(refusal) => refusal,
            },
            (Method::Post, "/api/control") => match session() {
                Ok(session) => control(&session, &query),
                Err(refusal) => refusal,
            },
            (Method::Post, "/api/save") => match session() {
                Ok(session) => self.save(&session, &body),
                Err(refusal) => refusal,
            },
            _ => Answer::refused(404, format!("no such page: {} {path}", request.method())),
        };
        respond(request, answer);
    }

    /// Refuses a request from elsewhere: a `Host` not its own, an `Origin` of another
    /// site, and a request that changes something without the page's token.
    fn admit(&self, request: &Request) -> Result<(), Answer> {
        let value = |name: &str| header_value(request, name);
        let host = value("Host").unwrap_or_default();
        // Listening on every address (`--host 0.0.0.0`), any of them named by its number
        // is this server; a name could be another site's rebound to it.
        let any_address = self.settings.host.is_unspecified()
            && host
                .parse::<SocketAddr>()
                .is_ok_and(|a| a.port() == self.port);
        if !self.hosts.contains(&host) && !any_address {
            return Err(Answer::refused(
                403,
                format!("not this server's host: {host:?}"),
            ));
        }
        if let Some(origin) = value("Origin") {
            if origin != format!("http://{host}") {
                return Err(Answer::refused(
                    403,
                    format!("a request from another site: {origin}"),
                ));
            }
        }
        if request.method() != &Method::Get
            && value("X-Strata-Token").as_deref() != Some(&self.token)
        {
            return Err(Answer::refused(403, "a request without the page's token"));
        }
        Ok(())
    }

    /// The key registry for the form, and the run file given on the command line.
    fn keys(&self) -> Answer {
        let sections: Vec<Value> = SECTIONS
            .iter()
            .map(|section| {
                let keys: Vec<Value> = section
                    .keys
                    .iter()
                    .map(|key| {
                        let (kind, choices) = match key {
                            Key::Int(_) => ("integer", vec![]),
                            Key::Num(_) => ("number", vec![]),
                            Key::Choice(c) => ("choice", c.choices.to_vec()),
                            Key::Bool(_) => ("boolean", vec![]),
                            Key::Window(_) => ("window", vec![]),
                        };
                        json!({
                            "name": key.name(),
                            "kind": kind,
                            "choices": choices,
                            "meaning": key.meaning(),
                            "accepted": key.accepted(),
                            "default": key.default(),
                        })
                    })
                    .collect();
                json!({ "table": section.table, "model": section.model, "keys": keys })
            })
            .collect();
        let initial = self.settings.initial.as_ref().map(
            |(name, text)| json!({ "name": name, "values": RunConfig::stated(name, text).ok() }),
        );
        Answer::json(200, json!({ "sections": sections, "initial": initial }))
    }

    /// Starts a run of the run file `body` (its name `file`, for a save's `summary.json`),
    /// unless as many run as there are cores.
    fn start(&self, body: &[u8], file: &str, speed: Option<f64>) -> Answer {
        let config = match parse(body) {
            Ok(config) => config,
            Err(e) => return config_refusal(&e),
        };
        let mut sessions = self.sessions();
        let running = sessions.values().filter(|s| !s.is_over()).count();
        if running >= self.most {
            return Answer::refused(
                429,
                format!(
                    "{running} runs at once already, one a core: stop one (or close its page) \
                     first"
                ),
            );
        }
        let mut next = self.next.lock().unwrap_or_else(|e| e.into_inner());
        let id = *next;
        *next += 1;
        sessions.insert(id, Session::start(config, file.to_string(), speed));
        Answer::json(200, json!({ "session": id }))
    }

    /// Writes the run of `session`'s run file under the runs folder, as `strata run` does,
    /// into the folder named `body`.
    fn save(&self, session: &Session, body: &[u8]) -> Answer {
        let name = String::from_utf8_lossy(body);
        let name = match plain_name(&name) {
            Ok(name) => name,
            Err(message) => return Answer::refused(400, message),
        };
        let out = self.settings.runs.join(name);
        let settings = Settings {
            config: session.config.clone(),
            config_file: PathBuf::from(&session.file),
            out: out.clone(),
            force: false,
        };
        let command = ["strata".to_string(), "serve".to_string()];
        let watch = Watch {
            progress: Progress::hidden(),
            memory: memory_budget(),
            cancel: &self.cancel,
            command: &command,
            live: None,
        };
        match run_watched(&settings, watch) {
            Ok(finished) => Answer::json(
                200,
                json!({
                    "folder": finished.folder.display().to_string(),
                    "headline": finished.outcome.headline,
                }),
            ),
            Err(e) => Answer::refused(409, format!("{e:#}")),
        }
    }
}

/// A page's command to a run.
fn control(session: &Session, query: &HashMap<&str, &str>) -> Answer {
    let command = match query.get("do").copied() {
        Some("pause") => Command::Pause,
        Some("resume") => Command::Resume,
        Some("step") => Command::Step,
        Some("stop") => {
            session.stop();
            return Answer::json(200, json!({ "state": "stopping" }));
        }
        Some("speed") => match speed(query) {
            Ok(speed) => Command::Speed(speed),
            Err(refusal) => return refusal,
        },
        other => {
            return Answer::refused(
                400,
                format!("{other:?}: the commands are pause, resume, step, stop and speed"),
            )
        }
    };
    session.command(command);
    Answer::json(200, json!({ "state": session.state().word() }))
}

/// The speed of `value=` or `speed=`: steps (or time) a second, above 0; 0 or none for as
/// fast as it goes.
fn speed(query: &HashMap<&str, &str>) -> Result<Option<f64>, Answer> {
    let Some(value) = query.get("value").or_else(|| query.get("speed")) else {
        return Ok(None);
    };
    match value.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(Some(v)),
        Ok(0.0) => Ok(None),
        _ => Err(Answer::refused(
            400,
            format!(
                "speed {value:?}: steps (or time) a second, above 0, or 0 for as fast as it \
                 goes"
            ),
        )),
    }
}

/// The run file of the page, validated as `strata check` validates one.
fn parse(body: &[u8]) -> Result<RunConfig, ConfigError> {
    let text = String::from_utf8_lossy(body);
    RunConfig::parse("the page", &text, &[])
}

/// A bad run file: the message `strata check` gives, and the key it names.
fn config_refusal(error: &ConfigError) -> Answer {
    let key = match error {
        ConfigError::Key { key, .. } => Some(key.clone()),
        _ => None,
    };
    Answer::json(
        400,
        json!({ "ok": false, "error": error.to_string(), "key": key }),
    )
}

/// The run file of a run folder (its `config.toml`), named by the body.
fn load_folder(body: &[u8]) -> Answer {
    let folder = PathBuf::from(String::from_utf8_lossy(body).trim());
    let file = folder.join("config.toml");
    if !folder.join(crate::output::SUMMARY).is_file() {
        return Answer::refused(
            400,
            format!("{}: not a run folder (no summary.json)", folder.display()),
        );
    }
    match std::fs::read_to_string(&file) {
        Ok(text) => match RunConfig::stated(&file.display().to_string(), &text) {
            Ok(values) => Answer::json(
                200,
                json!({ "name": folder_name(&folder), "values": values }),
            ),
            Err(e) => config_refusal(&e),
        },
        Err(e) => Answer::refused(400, format!("{}: {e}", file.display())),
    }
}

fn folder_name(folder: &Path) -> String {
    folder
        .file_name()
        .map_or("run".into(), |n| n.to_string_lossy().into_owned())
}

/// The body of `request`, refused beyond [`MAX_BODY`].
fn read_body(request: &mut Request) -> Result<Vec<u8>, Answer> {
    if request.body_length().is_some_and(|n| n > MAX_BODY) {
        return Err(Answer::refused(
            413,
            format!("a body over {MAX_BODY} bytes"),
        ));
    }
    let mut body = Vec::new();
    let read = request
        .as_reader()
        .take(MAX_BODY as u64 + 1)
        .read_to_end(&mut body);
    match read {
        Ok(_) if body.len() > MAX_BODY => Err(Answer::refused(
            413,
            format!("a body over {MAX_BODY} bytes"),
        )),
        Ok(_) => Ok(body),
        Err(e) => Err(Answer::refused(
            400,
            format!("cannot read the request: {e}"),
        )),
    }
}

/// The value of the header `name` of `request`.
fn header_value(request: &Request, name: &str) -> Option<String> {
    request
        .headers()
        .iter()
        .find(|h| h.field.as_str().as_str().eq_ignore_ascii_case(name))
        .map(|h| h.value.as_str().to_string())
}

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("a plain header")
}

fn respond(request: Request, answer: Answer) {
    let response = Response::new(
        StatusCode(answer.status),
        vec![
            header("Content-Type", answer.kind),
            header("Cache-Control", "no-store"),
            header("X-Content-Type-Options", "nosniff"),
        ],
        Cursor::new(answer.body.clone()),
        Some(answer.body.len()),
        None,
    );
    let _ = request.respond(response);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_save_is_named_by_a_plain_file_name() {
        assert_eq!(plain_name(" fig3a-1.run_2 "), Ok("fig3a-1.run_2"));
        for bad in [
            "",
            "..",
            ".hidden",
            "a/b",
            "../up",
            "a\\b",
            "x y",
            &"n".repeat(65),
        ] {
            assert!(plain_name(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn tokens_are_128_bits_of_hex_and_differ() {
        let (a, b) = (token(), token());
        assert_eq!(a.len(), 32);
        assert!(a.chars().all(|c| c.is_ascii_hexdigit()));
        assert_ne!(a, b);
    }
}
