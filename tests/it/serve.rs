//! `strata serve` over HTTP, as a page talks to it: the page and its form, validation,
//! runs started, paused, stepped and saved, and the refusals of a local server (another
//! site's `Origin` or `Host`, no token, a body too big, a name with a path, more runs than
//! cores). The page itself is tested in Chromium by `tests/browser/serve.mjs`.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::common::{scratch, strata_in, text};

/// A running `strata serve`, stopped (SIGINT) when dropped.
struct Served {
    child: Child,
    /// `127.0.0.1:PORT`.
    host: String,
    token: String,
    dir: PathBuf,
}

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name)
        .display()
        .to_string()
}

/// A response: its status and body.
struct Answer {
    status: u16,
    body: String,
}

impl Served {
    /// `strata serve ARGS --port 0` in a scratch folder of its own.
    fn start(name: &str, args: &[&str]) -> Served {
        let dir = scratch(name);
        let mut child = Command::new(env!("CARGO_BIN_EXE_strata"))
            .arg("serve")
            .args(args)
            .args(["--port", "0"])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("strata serve starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let host = line
            .split("http://")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .unwrap_or_else(|| panic!("no address in {line:?}"))
            .to_string();
        let mut served = Served {
            child,
            host,
            token: String::new(),
            dir,
        };
        let page = served.get("/");
        assert_eq!(page.status, 200);
        let at = page.body.find("name=\"strata-token\" content=\"").unwrap() + 29;
        served.token = page.body[at..at + 32].to_string();
        served
    }

    /// A request with these headers (and `Host` the server's unless given).
    fn request(&self, method: &str, path: &str, headers: &[(&str, &str)], body: &[u8]) -> Answer {
        let mut stream = TcpStream::connect(&self.host).unwrap();
        let mut head = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
        if !headers.iter().any(|(name, _)| *name == "Host") {
            head.push_str(&format!("Host: {}\r\n", self.host));
        }
        for (name, value) in headers {
            head.push_str(&format!("{name}: {value}\r\n"));
        }
        head.push_str(&format!("Content-Length: {}\r\n\r\n", body.len()));
        stream.write_all(head.as_bytes()).unwrap();
        let _ = stream.write_all(body);
        let mut response = Vec::new();
        let _ = stream.read_to_end(&mut response);
        let response = text(&response);
        let status = response
            .split(' ')
            .nth(1)
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no status in {response:?}"));
        let body = response
            .split_once("\r\n\r\n")
            .map_or(String::new(), |(_, b)| b.to_string());
        Answer { status, body }
    }

    fn get(&self, path: &str) -> Answer {
        self.request("GET", path, &[], b"")
    }

    /// A POST with the page's token.
    fn post(&self, path: &str, body: &[u8]) -> Answer {
        self.request("POST", path, &[("X-Strata-Token", &self.token)], body)
    }

    /// Starts the run of `file` at `speed`; its session.
    fn run(&self, file: &str, speed: f64) -> u64 {
        let body = std::fs::read(file).unwrap();
        let answer = self.request(
            "POST",
            &format!("/api/start?speed={speed}"),
            &[("X-Strata-Token", &self.token), ("X-Strata-File", file)],
            &body,
        );
        assert_eq!(answer.status, 200, "{}", answer.body);
        let at = answer.body.find("\"session\":").unwrap() + 10;
        answer.body[at..].trim_end_matches('}').parse().unwrap()
    }

    /// Reads the events of `session` until one has `data` that `wanted` accepts; the data.
    fn event(&self, session: u64, event: &str, wanted: impl Fn(&str) -> bool) -> String {
        let mut stream = TcpStream::connect(&self.host).unwrap();
        let request = format!(
            "GET /api/events?session={session} HTTP/1.1\r\nHost: {}\r\n\r\n",
            self.host
        );
        stream.write_all(request.as_bytes()).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
        let mut lines = BufReader::new(stream).lines();
        let mut current = String::new();
        while let Some(Ok(line)) = lines.next() {
            if let Some(name) = line.strip_prefix("event: ") {
                current = name.to_string();
            } else if let Some(data) = line.strip_prefix("data: ") {
                if current == event && wanted(data) {
                    return data.to_string();
                }
            }
        }
        panic!("no {event} event as wanted");
    }

    fn control(&self, session: u64, what: &str) -> Answer {
        self.post(&format!("/api/control?session={session}&do={what}"), b"")
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .args(["-INT", &self.child.id().to_string()])
            .stderr(Stdio::null())
            .status();
        let _ = self.child.wait();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The step a frame event says: `{"n": 3, "at": "step 120"}`.
fn step_of(data: &str) -> u64 {
    data.split("step ")
        .nth(1)
        .and_then(|s| s.trim_end_matches(['"', '}']).parse().ok())
        .unwrap_or_else(|| panic!("no step in {data}"))
}

#[test]
fn the_page_its_form_and_the_messages_of_strata_check() {
    let fig3a = example("fig3a.toml");
    let served = Served::start("serve-form", &[&fig3a]);
    let keys = served.get("/api/keys").body;
    for name in [
        "\"N1 .. NK\"",
        "\"theta11\"",
        "\"max_height\"",
        "\"annotate\"",
    ] {
        assert!(keys.contains(name), "{name} not in the registry");
    }
    assert!(
        keys.contains("\"s22\":5"),
        "the run file's values fill the form"
    );
    // A bad value: the message `strata check` gives for the same file, with its key.
    let bad = "[lattice]\ncolumns = 200\nN1 = -3\nN2 = 10\ns11 = 4\ns12 = 7\ns21 = 2\ns22 = 5\n\
               [stop]\nsteps = 10\n";
    let answer = served.post("/api/check", bad.as_bytes());
    assert_eq!(answer.status, 400);
    std::fs::write(served.dir.join("bad.toml"), bad).unwrap();
    let check = text(&strata_in(&served.dir, &["check", "bad.toml"]).stderr);
    let message = check.split("bad.toml: ").nth(1).unwrap().trim();
    assert!(
        answer.body.contains(message),
        "{} against {message}",
        answer.body
    );
    assert!(
        answer.body.contains("\"key\":\"lattice.N1\""),
        "{}",
        answer.body
    );
    let good = served.post("/api/check", bad.replace("-3", "10").as_bytes());
    assert_eq!(good.status, 200, "{}", good.body);
}

#[test]
fn a_run_pauses_steps_and_saves_as_strata_run_writes_it() {
    let fig3a = example("fig3a.toml");
    let served = Served::start("serve-run", &[]);
    let session = served.run(&fig3a, 500.0);
    served.event(session, "frame", |_| true);
    assert_eq!(served.control(session, "pause").status, 200);
    served.event(session, "state", |s| s == "paused");
    // Paused (the run held at its next step, drawn there), a step goes one step further,
    // and no more.
    std::thread::sleep(Duration::from_millis(300));
    let held = step_of(&served.event(session, "frame", |_| true));
    served.control(session, "step");
    let stepped = served.event(session, "frame", |d| step_of(d) != held);
    assert_eq!(step_of(&stepped), held + 1);
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(step_of(&served.event(session, "frame", |_| true)), held + 1);
    served.control(session, "speed&value=0");
    served.control(session, "resume");
    let end = served.event(session, "end", |_| true);
    assert!(end.contains("\"verdict\": \"stratified\""), "{end}");
    let png = served.get(&format!("/api/frame?session={session}"));
    assert_eq!(png.status, 200);
    // Saved: the folder `strata run` writes, the same pile and series.
    let saved = served.post(&format!("/api/save?session={session}"), b"from-the-page");
    assert_eq!(saved.status, 200, "{}", saved.body);
    assert!(saved.body.contains("runs/from-the-page"), "{}", saved.body);
    let by_run = strata_in(&served.dir, &["run", &fig3a, "--out", "by-run"]);
    assert!(by_run.status.success());
    for file in [
        "pile.npy",
        "series.csv",
        "config.toml",
        "pile.png",
        "dynamics.gif",
    ] {
        let ours = std::fs::read(served.dir.join("runs/from-the-page").join(file)).unwrap();
        let theirs = std::fs::read(served.dir.join("by-run").join(file)).unwrap();
        assert!(ours == theirs, "{file} differs from strata run's");
    }
    // A save never replaces a folder.
    let again = served.post(&format!("/api/save?session={session}"), b"from-the-page");
    assert_eq!(again.status, 409, "{}", again.body);
}

#[test]
fn a_local_server_refuses_what_a_page_elsewhere_would_send() {
    let fig3a = example("fig3a.toml");
    let served = Served::start("serve-refusals", &[]);
    let file = std::fs::read(&fig3a).unwrap();
    let token = served.token.clone();
    let refused = |answer: Answer, status: u16, says: &str| {
        assert_eq!(answer.status, status, "{}", answer.body);
        assert!(answer.body.contains(says), "{}", answer.body);
    };
    refused(
        served.request("POST", "/api/start", &[], &file),
        403,
        "without the page's token",
    );
    refused(
        served.request("POST", "/api/start", &[("X-Strata-Token", "0123")], &file),
        403,
        "without the page's token",
    );
    let foreign = [
        ("X-Strata-Token", token.as_str()),
        ("Origin", "http://evil.example"),
    ];
    refused(
        served.request("POST", "/api/start", &foreign, &file),
        403,
        "another site",
    );
    // DNS rebinding: a page of another name that resolves here.
    refused(
        served.request("GET", "/", &[("Host", "evil.example")], b""),
        403,
        "not this server's host",
    );
    let big = vec![b'#'; 70_000];
    refused(served.post("/api/check", &big), 413, "a body over");
    let session = served.run(&fig3a, 1.0);
    for name in ["../escape", "a/b", ".hidden", "x y"] {
        refused(
            served.post(&format!("/api/save?session={session}"), name.as_bytes()),
            400,
            "a save's name is a file name",
        );
    }
    assert!(!served.dir.join("escape").exists());
    // One run a core: one more is refused.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for _ in 1..cores {
        served.run(&fig3a, 1.0);
    }
    let one_more = served.request(
        "POST",
        "/api/start?speed=1",
        &[("X-Strata-Token", &token)],
        &file,
    );
    refused(one_more, 429, "one a core");
}

#[test]
fn a_closed_page_leaves_nothing_running_and_ctrl_c_stops_the_server() {
    let fig3a = example("fig3a.toml");
    let mut served = Served::start("serve-closed", &[]);
    let session = served.run(&fig3a, 1.0);
    served.event(session, "frame", |_| true);
    // The page has gone (its stream closed): after the grace period, the run is stopped
    // and forgotten.
    let begun = Instant::now();
    loop {
        let frame = served.get(&format!("/api/frame?session={session}"));
        if frame.status == 404 {
            break;
        }
        assert!(
            begun.elapsed() < Duration::from_secs(20),
            "the run still goes on"
        );
        std::thread::sleep(Duration::from_millis(250));
    }
    assert!(begun.elapsed() >= Duration::from_secs(4));
    let _ = Command::new("kill")
        .args(["-INT", &served.child.id().to_string()])
        .status();
    let begun = Instant::now();
    let status = loop {
        if let Some(status) = served.child.try_wait().unwrap() {
            break status;
        }
        assert!(
            begun.elapsed() < Duration::from_secs(5),
            "the server did not stop"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert_eq!(status.code(), Some(130));
}
