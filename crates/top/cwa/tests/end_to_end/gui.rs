//! The GUI in a real browser: Debian's Chromium, headless, driven
//! through chromedriver (WebDriver) against a real `cwa serve` on loopback.
//!
//! Without `chromium` and `chromedriver` on the machine the test says why
//! and passes, unless `CWA_REQUIRE_BROWSER=1` (as `.ci/run` sets, after
//! installing them), when it fails. Screenshots of each state go to
//! `out/gui-test/` at the workspace root.

use crate::support;
use crate::support::{repo, v};

use fantoccini::actions::{InputSource, MouseActions, PointerAction, MOUSE_BUTTON_LEFT};
use fantoccini::{Client, Locator};
use serde_json::{json, Value};
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};
use support::{browser, chromedriver, serve};

fn temp_dir(name: &str) -> support::Scratch {
    support::Scratch::new("gui", name)
}

/// The run's token of the test's server.
static TOKEN: std::sync::OnceLock<String> = std::sync::OnceLock::new();

fn http(addr: &str, method: &str, path: &str, body: Option<&Value>) -> (u16, Value) {
    let body = body.map(|b| b.to_string());
    let r = support::authed(addr, TOKEN.get().unwrap(), method, path, body.as_deref());
    (r.status, r.json())
}

fn state(addr: &str) -> Value {
    http(addr, "GET", "/state", None).1
}

/// Polls `/state` until `pred` holds, at most `secs`; returns the state.
/// The first state within `secs` that `pred` accepts, or the last read.
fn wait_state_for(addr: &str, secs: f64, pred: impl Fn(&Value) -> bool) -> Result<Value, Value> {
    let t = Instant::now();
    loop {
        let s = state(addr);
        if pred(&s) {
            return Ok(s);
        }
        if t.elapsed().as_secs_f64() > secs {
            return Err(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn wait_state(addr: &str, secs: f64, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    wait_state_for(addr, secs, pred)
        .unwrap_or_else(|s| panic!("{what}: not within {secs} s; last state {s}"))
}

async fn js(c: &Client, script: &str) -> Value {
    c.execute(script, vec![]).await.unwrap()
}

async fn wait_js(c: &Client, script: &str, secs: f64, what: &str) -> Value {
    let t = Instant::now();
    loop {
        let v = js(c, script).await;
        if v.as_bool() == Some(true) {
            return v;
        }
        assert!(
            t.elapsed().as_secs_f64() < secs,
            "{what}: not within {secs} s"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

async fn shot(c: &Client, name: &str) {
    let dir = repo().join("out/gui-test");
    std::fs::create_dir_all(&dir).unwrap();
    let png = c.screenshot().await.unwrap();
    std::fs::write(dir.join(name), png).unwrap();
}

/// Holds the on-screen stick pushed by `(dx, dy)` pixels from its centre
/// (screen up is forward): pointer down at the centre (neutral first, as
/// the switch-on inhibit wants), then a slow move.
async fn push_stick(c: &Client, dx: f64, dy: f64) {
    js(
        c,
        "document.getElementById('stick').scrollIntoView({ block: 'center' }); return true",
    )
    .await;
    let stick = c.find(Locator::Css("#stick")).await.unwrap();
    let actions = MouseActions::new("mouse".into())
        .then(PointerAction::MoveToElement {
            element: stick,
            duration: None,
            x: 0.0,
            y: 0.0,
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::Pause {
            duration: Duration::from_millis(150),
        })
        .then(PointerAction::MoveBy {
            duration: Some(Duration::from_millis(300)),
            x: dx,
            y: dy,
        });
    c.perform_actions(actions).await.unwrap();
}

/// A finger put down at `at` pixels from the stick's centre and dragged
/// by `by` over `ms` milliseconds at once, with no pause: one motion.
async fn touch_and_drag(c: &Client, at: (f64, f64), by: (f64, f64), ms: u64) {
    js(
        c,
        "document.getElementById('stick').scrollIntoView({ block: 'center' }); return true",
    )
    .await;
    let stick = c.find(Locator::Css("#stick")).await.unwrap();
    let actions = MouseActions::new("mouse".into())
        .then(PointerAction::MoveToElement {
            element: stick,
            duration: None,
            x: at.0,
            y: at.1,
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::MoveBy {
            duration: Some(Duration::from_millis(ms)),
            x: by.0,
            y: by.1,
        });
    c.perform_actions(actions).await.unwrap();
}

async fn drive_state(c: &Client) -> String {
    js(
        c,
        "return document.getElementById('drive-state').textContent",
    )
    .await
    .as_str()
    .unwrap_or("")
    .to_string()
}

async fn release_stick(c: &Client) {
    let actions = MouseActions::new("mouse".into()).then(PointerAction::Up {
        button: MOUSE_BUTTON_LEFT,
    });
    c.perform_actions(actions).await.unwrap();
    c.release_actions().await.unwrap();
}

/// Clicks the display at `(x, y)` pixels from its centre.
async fn click_display(c: &Client, x: f64, y: f64) {
    let display = c.find(Locator::Css("#display")).await.unwrap();
    let actions = MouseActions::new("mouse".into())
        .then(PointerAction::MoveToElement {
            element: display,
            duration: None,
            x,
            y,
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::Up {
            button: MOUSE_BUTTON_LEFT,
        });
    c.perform_actions(actions).await.unwrap();
}

/// Drags on the display from `a` to `b` (pixels from its centre).
async fn drag_display(c: &Client, a: (f64, f64), b: (f64, f64)) {
    let display = c.find(Locator::Css("#display")).await.unwrap();
    let actions = MouseActions::new("mouse".into())
        .then(PointerAction::MoveToElement {
            element: display,
            duration: None,
            x: a.0,
            y: a.1,
        })
        .then(PointerAction::Down {
            button: MOUSE_BUTTON_LEFT,
        })
        .then(PointerAction::MoveBy {
            duration: Some(Duration::from_millis(200)),
            x: b.0 - a.0,
            y: b.1 - a.1,
        })
        .then(PointerAction::Up {
            button: MOUSE_BUTTON_LEFT,
        });
    c.perform_actions(actions).await.unwrap();
}

async fn click(c: &Client, css: &str) {
    c.find(Locator::Css(css))
        .await
        .unwrap()
        .click()
        .await
        .unwrap();
}

async fn type_into(c: &Client, css: &str, text: &str) {
    let e = c.find(Locator::Css(css)).await.unwrap();
    e.clear().await.unwrap();
    e.send_keys(text).await.unwrap();
}

/// Prints a step with the time since the test began (seen on failure).
fn step(t0: Instant, what: &str) {
    eprintln!("[{:5.1} s] {what}", t0.elapsed().as_secs_f64());
}

#[tokio::test]
async fn the_gui_in_a_real_browser() {
    let t0 = Instant::now();
    let dir = temp_dir("browser");
    let Some((_driver, port)) = chromedriver(&dir) else {
        let why = "chromium and chromedriver are not installed (apt-get install chromium chromium-driver)";
        assert!(
            std::env::var_os("CWA_REQUIRE_BROWSER").is_none(),
            "CWA_REQUIRE_BROWSER is set but {why}"
        );
        eprintln!("skipped: {why}");
        return;
    };
    let served = serve(&dir);
    let addr = served.http.clone();
    TOKEN.set(served.token.clone()).unwrap();
    let _browser_processes = support::ProfileGuard(dir.join("profile"));
    let c = browser(port, &dir.join("profile")).await;

    step(t0, "without the token");
    // Opened without the token, the page loads but nothing else does, and
    // it says what to do.
    c.goto(&format!("http://{addr}/")).await.unwrap();
    wait_js(
        &c,
        "return document.getElementById('drive-state').textContent.indexOf('open the address that cwa serve printed') >= 0",
        10.0,
        "the page says it lacks the token",
    )
    .await;
    assert!(state(&addr)["client"].is_null(), "the page did not connect");
    let _ = support::browser_log(&c).await;

    // The address cwa serve printed: the page keeps the token in its tab,
    // and it leaves the address bar.
    let page = format!("http://{addr}/?token={}", served.token);
    c.goto(&page).await.unwrap();

    step(t0, "load");
    the_page_loads_cleanly(&c, &addr).await;
    step(t0, "modes");
    each_mode_button_sets_the_mode(&c, &addr).await;
    step(t0, "drive by the stick");
    the_stick_drives_and_the_display_follows(&c, &addr).await;
    step(t0, "touch and drag in one motion");
    a_touch_and_drag_drives(&c, &addr, &page).await;
    step(t0, "a touch on the ring");
    a_touch_on_the_ring_is_held(&c, &addr, &page).await;
    step(t0, "fit");
    fit_shows_the_security_region(&c).await;
    step(t0, "close the page");
    closing_the_page_stops_the_chair(&c, &addr, &page).await;
    step(t0, "initial pose");
    reset_puts_the_chair_at_the_typed_pose(&c, &addr).await;
    step(t0, "edit and save");
    an_edited_path_is_saved_and_listed(&c, &addr, &dir).await;
    step(t0, "invalid edit");
    an_invalid_edit_shows_its_reason(&c, &dir).await;
    step(t0, "walk-through");
    walk_through_makes_a_path_cwa_sim_accepts(&c, &addr, &dir).await;
    step(t0, "choose the taught path");
    choosing_the_taught_path_follows_it(&c).await;
    step(t0, "the ward on its map");
    let ward = the_ward_is_drawn_on_its_map(&c).await;
    step(t0, "plan to here");
    plan_to_here_saves_a_path_through_the_door(&c, &ward).await;
    c.close().await.unwrap();
}

/// A world point's offset from the display's centre (CSS pixels), and
/// the canvas's pixel there (scripts of the step "the ward on its map").
const AT: &str = "const a = window.cwa, v = a.view, d = document.getElementById('display');\n\
         const off = (x, y) => [(x - v.cx) * v.scale, -(y - v.cy) * v.scale];\n\
         const px = (x, y) => { const o = off(x, y), r = window.devicePixelRatio || 1;\n\
           return Array.from(d.getContext('2d').getImageData(Math.round((d.clientWidth / 2 + o[0]) * r), Math.round((d.clientHeight / 2 + o[1]) * r), 1, 1).data); };\n";

/// The browser test's step "load" ([`the_gui_in_a_real_browser`]).
async fn the_page_loads_cleanly(c: &Client, addr: &str) {
    // The page loads with no console error.
    wait_js(
        c,
        "return window.cwaReady === true && !!window.cwa.st",
        10.0,
        "the page starts",
    )
    .await;
    let errors = js(c, "return window.cwaErrors").await;
    assert_eq!(errors, json!([]), "console errors on load");
    // Chromium's own log: no error of any kind (a missing favicon is one).
    let log = support::browser_log(c).await;
    let severe: Vec<&Value> = log.iter().filter(|e| e["level"] == "SEVERE").collect();
    assert!(
        severe.is_empty(),
        "Chromium logged errors on load: {severe:?}"
    );
    assert_eq!(
        js(c, "return location.href").await,
        json!(format!("http://{addr}/")),
        "the token left the address bar"
    );
    // The β the loop holds is on the slider, with its l_max.
    wait_js(
        c,
        "return document.getElementById('beta-value').textContent.indexOf('l_max') >= 0",
        3.0,
        "β and l_max shown from the state",
    )
    .await;
    shot(c, "01-loaded-1280x800.png").await;
    c.set_window_size(800, 1280).await.unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    shot(c, "01-loaded-800x1280.png").await;
    c.set_window_size(1280, 800).await.unwrap();
}

/// The browser test's step "modes" ([`the_gui_in_a_real_browser`]).
async fn each_mode_button_sets_the_mode(c: &Client, addr: &str) {
    // Each mode button changes the server's mode.
    for mode in ["free", "constrained", "auto", "elastic"] {
        click(c, &format!("[data-mode=\"{mode}\"]")).await;
        wait_state(addr, 2.0, &format!("mode {mode}"), |s| s["mode"] == mode);
    }
}

/// The browser test's step "drive by the stick" ([`the_gui_in_a_real_browser`]).
async fn the_stick_drives_and_the_display_follows(c: &Client, addr: &str) {
    // Dragging the stick forward moves the chair; the display follows;
    // releasing the stick stops the chair.
    let before = state(addr);
    let pauses = support::pauses::Pauses::watch();
    push_stick(c, 0.0, -55.0).await;
    let moving = wait_state(addr, 3.0, "the chair moves", |s| v(s) > 0.2);
    // Stale only just after a pause of the machine (support::pauses).
    assert!(
        moving["safety"] == "ok" || pauses.explain(Instant::now()),
        "{moving}"
    );
    assert!(moving["client"].is_string(), "the page drives: {moving}");
    tokio::time::sleep(Duration::from_millis(1200)).await;
    let s = state(addr);
    let moved = ((s["pose"]["x_m"].as_f64().unwrap() - before["pose"]["x_m"].as_f64().unwrap())
        .powi(2)
        + (s["pose"]["y_m"].as_f64().unwrap() - before["pose"]["y_m"].as_f64().unwrap()).powi(2))
    .sqrt();
    assert!(moved > 0.3, "moved {moved} m");
    let drawn = js(c, "return window.cwa.lastDrawnPose").await;
    let dx = drawn["x_m"].as_f64().unwrap() - s["pose"]["x_m"].as_f64().unwrap();
    let dy = drawn["y_m"].as_f64().unwrap() - s["pose"]["y_m"].as_f64().unwrap();
    assert!(
        (dx * dx + dy * dy).sqrt() < 0.3,
        "the drawn chair {drawn} is where the chair is {s}"
    );
    assert_eq!(
        drawn["view_cx"], drawn["x_m"],
        "the display follows the chair"
    );
    shot(c, "02-driving.png").await;
    release_stick(c).await;
    let released = Instant::now();
    wait_state(addr, 4.0, "released: the chair stops", |s| v(s) == 0.0);
    eprintln!(
        "stick released → stopped in {:.0} ms",
        released.elapsed().as_secs_f64() * 1e3
    );
}

/// The browser test's step "touch and drag in one motion" ([`the_gui_in_a_real_browser`]).
async fn a_touch_and_drag_drives(c: &Client, addr: &str, page: &str) {
    // As people do: the finger lands on the knob (off its centre) and
    // drags at once. The page sends the neutral it landed on first, so the
    // switch-on inhibit lets the drag drive. A fresh page: a new link
    // session, whose first frames the inhibit watches.
    c.goto(page).await.unwrap();
    wait_js(
        c,
        "return window.cwaReady === true && !!window.cwa.st && !!document.querySelector('#drive-state')",
        10.0,
        "a fresh page (a new link session)",
    )
    .await;
    touch_and_drag(c, (9.0, 7.0), (0.0, -55.0), 200).await;
    let moving = wait_state(addr, 3.0, "a touch-and-drag drives", |s| v(s) > 0.2);
    assert_eq!(moving["safety"], "ok", "{moving}");
    release_stick(c).await;
    wait_state(addr, 4.0, "released again", |s| v(s) == 0.0);
}

/// The browser test's step "a touch on the ring" ([`the_gui_in_a_real_browser`]).
async fn a_touch_on_the_ring_is_held(c: &Client, addr: &str, page: &str) {
    // Put down on the ring (outside the knob), the stick is deflected at
    // once: the inhibit holds the chair, and the page says what to do.
    c.goto(page).await.unwrap();
    wait_js(
        c,
        "return window.cwaReady === true && !!window.cwa.st && !!document.querySelector('#drive-state')",
        10.0,
        "a fresh page (a new link session)",
    )
    .await;
    touch_and_drag(c, (0.0, -60.0), (0.0, -2.0), 50).await;
    wait_state(addr, 2.0, "inhibited", |s| s["safety"] == "inhibited");
    let t = Instant::now();
    while !drive_state(c)
        .await
        .contains("Let the stick return to the centre")
    {
        assert!(
            t.elapsed().as_secs() < 3,
            "no advice: {:?}",
            drive_state(c).await
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(v(&state(addr)), 0.0, "held while inhibited");
    shot(c, "02b-inhibited.png").await;
    release_stick(c).await;
}

/// The browser test's step "fit" ([`the_gui_in_a_real_browser`]).
async fn fit_shows_the_security_region(c: &Client) {
    // "fit" shows the whole scene: the chair with its security region too;
    // a scale bar in metres is drawn.
    click(c, "#fit").await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let inside = js(
        c,
        "const a = window.cwa, p = a.st.pose, r = a.scene.security_radius_m, v = a.view;\n\
         const d = document.getElementById('display');\n\
         const sx = (x) => d.clientWidth / 2 + (x - v.cx) * v.scale, sy = (y) => d.clientHeight / 2 - (y - v.cy) * v.scale;\n\
         return sx(p.x_m - r) >= 0 && sx(p.x_m + r) <= d.clientWidth && sy(p.y_m + r) >= 0 && sy(p.y_m - r) <= d.clientHeight;",
    )
    .await;
    assert_eq!(
        inside,
        json!(true),
        "the security region is in view after fit"
    );
    let bar = js(c, "return window.cwa.scaleBar").await;
    assert!(
        bar["metres"].as_f64().unwrap() > 0.0 && bar["pixels"].as_f64().unwrap() > 30.0,
        "{bar}"
    );
    shot(c, "02c-fit.png").await;
    click(c, "#follow").await;
}

/// The browser test's step "close the page" ([`the_gui_in_a_real_browser`]).
async fn closing_the_page_stops_the_chair(c: &Client, addr: &str, page: &str) {
    // Closing the page stops the chair within the stale time (then the
    // ramp at the deceleration limit brings it to rest), and frees the
    // driver's place. The page is opened in a second tab, driven, closed.
    let first = c.window().await.unwrap();
    // Leaving the first page frees its place as driver.
    c.goto("about:blank").await.unwrap();
    wait_state(addr, 2.0, "the first page's place freed", |s| {
        s["client"].is_null()
    });
    let tab = c.new_window(true).await.unwrap();
    c.switch_to_window(tab.handle).await.unwrap();
    c.goto(page).await.unwrap();
    wait_js(
        c,
        "return window.cwaReady === true && !!window.cwa.st",
        10.0,
        "the page in a new tab",
    )
    .await;
    push_stick(c, 0.0, -55.0).await;
    let going = match wait_state_for(addr, 3.0, |s| v(s) > 0.2) {
        Ok(s) => s,
        Err(s) => {
            // On a loaded machine the new tab's frames can stall past the
            // resume window: the chair then waits for the centre, and says
            // why. As a person would: let go, push again.
            assert!(
                s["safety"] == "inhibited" && s["inhibit"] == "link-gap",
                "the chair does not move again: {s}"
            );
            eprintln!("the new tab's link stalled past the window: released and pushed again");
            release_stick(c).await;
            tokio::time::sleep(Duration::from_millis(300)).await;
            push_stick(c, 0.0, -55.0).await;
            wait_state(addr, 3.0, "moving again after the centre", |s| v(s) > 0.2)
        }
    };
    let v0 = v(&going);
    c.close_window().await.unwrap();
    let closed = Instant::now();
    let s = wait_state(addr, 1.0, "the page's link is gone", |s| {
        s["safety"] == "no-client" || s["safety"] == "stale"
    });
    let dt_ms = closed.elapsed().as_secs_f64() * 1e3;
    assert!(
        dt_ms < 100.0 + 200.0,
        "stop began {dt_ms:.0} ms after closing: {s}"
    );
    let stopped = wait_state(
        addr,
        1.0 + v0 / 0.5,
        "the chair stops after the page closed",
        |s| v(s) == 0.0,
    );
    eprintln!(
        "page closed → {} in {dt_ms:.0} ms, at rest in {:.0} ms (from {v0:.2} m/s)",
        s["safety"],
        closed.elapsed().as_secs_f64() * 1e3
    );
    let _ = stopped;
    wait_state(addr, 2.0, "the closed page's place as driver freed", |s| {
        s["client"].is_null()
    });
    c.switch_to_window(first).await.unwrap();
    c.goto(page).await.unwrap();
    wait_js(
        c,
        "return window.cwaReady === true && !!window.cwa.st",
        10.0,
        "the page again",
    )
    .await;
}

/// The browser test's step "initial pose" ([`the_gui_in_a_real_browser`]).
async fn reset_puts_the_chair_at_the_typed_pose(c: &Client, addr: &str) {
    // The initialisation zone: a pose typed in the fields, then Reset.
    type_into(c, "#init-x", "1.5").await;
    type_into(c, "#init-y", "-0.4").await;
    type_into(c, "#init-heading", "30").await;
    click(c, "#reset").await;
    let s = wait_state(addr, 2.0, "the chair at the new pose", |s| {
        (s["pose"]["x_m"].as_f64().unwrap() - 1.5).abs() < 1e-9
            && (s["pose"]["y_m"].as_f64().unwrap() + 0.4).abs() < 1e-9
    });
    assert!(
        (s["pose"]["heading_rad"].as_f64().unwrap() - 30f64.to_radians()).abs() < 1e-9,
        "{s}"
    );
}

/// The browser test's step "edit and save" ([`the_gui_in_a_real_browser`]).
async fn an_edited_path_is_saved_and_listed(c: &Client, addr: &str, dir: &Path) {
    // The editor creates a path, saves it, and it appears in #path-list.
    click(c, "#edit-new").await;
    for (x, y) in [(-240.0, 40.0), (-80.0, -60.0), (80.0, 60.0), (240.0, -20.0)] {
        click_display(c, x, y).await;
    }
    wait_js(
        c,
        "return window.cwa.edit.points.length === 4 && window.cwa.edit.samples.length > 10",
        5.0,
        "the live B-spline",
    )
    .await;
    shot(c, "03-editor.png").await;
    type_into(c, "#edit-name", "gui-test-path").await;
    click(c, "#edit-save").await;
    wait_js(
        c,
        "return !!document.querySelector('#path-list [data-path=\"gui-test-path\"]')",
        5.0,
        "the saved path listed",
    )
    .await;
    assert!(dir.join("paths/gui-test-path.toml").is_file());
    let listed = http(addr, "GET", "/api/paths", None).1;
    assert!(
        listed["paths"]
            .as_array()
            .unwrap()
            .contains(&json!("gui-test-path")),
        "{listed}"
    );
    // Saved again: the previous version is kept.
    click_display(c, 300.0, 80.0).await;
    click(c, "#edit-save").await;
    wait_js(
        c,
        "return document.getElementById('edit-hint').textContent.indexOf('saved') === 0",
        5.0,
        "saved again",
    )
    .await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert!(
        dir.join("paths/gui-test-path.toml.bak").is_file(),
        "a backup of the first version"
    );
}

/// The browser test's step "invalid edit" ([`the_gui_in_a_real_browser`]).
async fn an_invalid_edit_shows_its_reason(c: &Client, dir: &Path) {
    // An invalid edit shows its reason in #edit-error: a point dragged
    // onto its neighbour repeats it.
    click(c, "#edit-new").await;
    click_display(c, -100.0, 0.0).await;
    click_display(c, 100.0, 0.0).await;
    drag_display(c, (100.0, 0.0), (-100.0, 0.0)).await;
    wait_js(
        c,
        "return document.getElementById('edit-error').textContent.indexOf('repeats') >= 0",
        5.0,
        "the reason shown",
    )
    .await;
    type_into(c, "#edit-name", "bad-path").await;
    click(c, "#edit-save").await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let reason = c
        .find(Locator::Css("#edit-error"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        reason.contains("control point 1 repeats point 0"),
        "{reason}"
    );
    assert!(
        !dir.join("paths/bad-path.toml").exists(),
        "an invalid path is not saved"
    );
    shot(c, "04-invalid-edit.png").await;
    click(c, "#edit-cancel").await;
}

/// The browser test's step "walk-through" ([`the_gui_in_a_real_browser`]).
async fn walk_through_makes_a_path_cwa_sim_accepts(c: &Client, addr: &str, dir: &Path) {
    // Walk-through programming: record while driving in Free Mode; the
    // path file it makes is one `cwa sim` accepts.
    click(c, "[data-mode=\"free\"]").await;
    wait_state(addr, 2.0, "free mode", |s| s["mode"] == "free");
    click(c, "#wtp-record").await;
    wait_js(
        c,
        "return document.getElementById('wtp-status').textContent.indexOf('recording') === 0",
        3.0,
        "recording",
    )
    .await;
    push_stick(c, -20.0, -55.0).await;
    wait_state(addr, 3.0, "driving in free mode", |s| v(s) > 0.2);
    tokio::time::sleep(Duration::from_millis(2500)).await;
    release_stick(c).await;
    wait_state(addr, 4.0, "stopped", |s| v(s) == 0.0);
    shot(c, "05-walk-through-driven.png").await;
    click(c, "#wtp-stop").await;
    wait_js(c, "return !!window.cwa.edit && window.cwa.edit.points.length >= 2 && window.cwa.edit.samples.length > 2", 5.0, "the recorded control points in the editor").await;
    shot(c, "06-walk-through-path.png").await;
    type_into(c, "#edit-name", "gui-wtp").await;
    click(c, "#edit-save").await;
    wait_js(
        c,
        "return !!document.querySelector('#path-list [data-path=\"gui-wtp\"]')",
        5.0,
        "the taught path listed",
    )
    .await;
    let taught = dir.join("paths/gui-wtp.toml");
    // Start at the taught path's first point, heading to its second.
    let file: toml::Value = toml::from_str(&std::fs::read_to_string(&taught).unwrap()).unwrap();
    let pts = file["control_points"].as_array().unwrap();
    let p = |i: usize, k: usize| pts[i].as_array().unwrap()[k].as_float().unwrap();
    let heading_deg = (p(1, 1) - p(0, 1)).atan2(p(1, 0) - p(0, 0)).to_degrees();
    let start = format!(
        "[start]\nx_m = {}\ny_m = {}\nheading_deg = {heading_deg}\n",
        p(0, 0),
        p(0, 1)
    );
    let scenario = dir.join("taught.toml");
    std::fs::write(
        &scenario,
        format!(
            "name = \"taught by walk-through\"\n[path]\nfile = \"{}\"\n{start}[controller]\npreset = \"chair\"\nmode = \"elastic\"\n[input]\nkeyframes = [{{ t_s = 0.0, fx = 5.0, fy = 0.0 }}]\n[sim]\ndt_s = 0.01\nduration_s = 5.0\n",
            taught.display()
        ),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_cwa"))
        .arg("sim")
        .arg(&scenario)
        .arg("--out")
        .arg(dir.join("sim"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "cwa sim on the taught path: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The browser test's step "choose the taught path" ([`the_gui_in_a_real_browser`]).
async fn choosing_the_taught_path_follows_it(c: &Client) {
    // Choosing the taught path in #path-list makes the server follow it.
    click(c, "#path-list [data-path=\"gui-wtp\"]").await;
    wait_js(
        c,
        "return !!document.querySelector('#path-list .current[data-path=\"gui-wtp\"]')",
        5.0,
        "the taught path chosen",
    )
    .await;
    let errors = js(c, "return window.cwaErrors").await;
    assert_eq!(errors, json!([]), "console errors during the test");
    shot(c, "07-taught-path-chosen.png").await;
}

/// The browser test's step "the ward on its map" ([`the_gui_in_a_real_browser`]).
async fn the_ward_is_drawn_on_its_map(c: &Client) -> support::Served {
    // The same browser on a second server: the ward of
    // examples/scenarios/10_ward_map.toml. The map's image lies under
    // everything: after "fit", the canvas is dark on a wall and light in
    // the room.
    let ward_dir = temp_dir("ward");
    let ward = support::serve_with(
        &ward_dir,
        120.0,
        &[repo()
            .join("examples/scenarios/10_ward_map.toml")
            .to_str()
            .unwrap()],
    );
    let wa = ward.http.clone();
    c.goto(&format!("http://{wa}/?token={}", ward.token))
        .await
        .unwrap();
    let t = Instant::now();
    while js(
        c,
        "return window.cwaReady === true && !!window.cwa.st && !!window.cwa.mapImage",
    )
    .await
        != json!(true)
    {
        let why = js(c, "return [window.cwaReady === true, !!(window.cwa && window.cwa.st), !!(window.cwa && window.cwa.mapImage), window.cwaErrors]").await;
        assert!(
            t.elapsed().as_secs() < 15,
            "the ward's page with its map (ready, state, map, errors): {why}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    wait_js(
        c,
        "return window.cwaReady === true && !!window.cwa.st && !!window.cwa.mapImage",
        1.0,
        "the ward's page with its map",
    )
    .await;
    click(c, "#fit").await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    // The wall between the corridor and the room, left of the door (the
    // map's black under the obstacles' outlines; without the map, the
    // obstacles' fill, 156 grey); the free floor of the room (without the
    // map, the canvas is clear there).
    let wall = js(c, &format!("{AT} return px(3.0, 2.575);")).await;
    let floor = js(c, &format!("{AT} return px(7.0, 4.0);")).await;
    let rgb = |p: &Value, k: usize| p[k].as_u64().unwrap();
    eprintln!("canvas under a wall {wall}, on the floor {floor}");
    assert!(
        (0..3).all(|k| rgb(&wall, k) < 120) && rgb(&wall, 3) == 255,
        "the wall is not dark: {wall}"
    );
    assert!(
        (0..3).all(|k| rgb(&floor, k) > 200),
        "the floor is not light: {floor}"
    );
    shot(c, "08-ward-map.png").await;
    ward
}

/// The browser test's step "plan to here" ([`the_gui_in_a_real_browser`]).
async fn plan_to_here_saves_a_path_through_the_door(c: &Client, ward: &support::Served) {
    let wa = ward.http.clone();
    // Armed, pressed beside the bed at (9.5, 4.4) and dragged east: the
    // path planned from where the chair stands is previewed with its
    // figures, saved to the library, and runs through the door.
    click(c, "#plan-pick").await;
    let goal = js(c, &format!("{AT} return off(9.5, 4.4);")).await;
    let (gx, gy) = (goal[0].as_f64().unwrap(), goal[1].as_f64().unwrap());
    drag_display(c, (gx, gy), (gx + 40.0, gy)).await;
    wait_js(
        c,
        "return !!window.cwa.plan && !window.cwa.plan.pending && window.cwa.plan.samples.length > 10",
        10.0,
        "the planned path's preview",
    )
    .await;
    let plan = js(c, "return window.cwa.plan").await;
    assert!(
        plan["to"]["heading_deg"].as_f64().unwrap().abs() < 10.0,
        "heading east: {}",
        plan["to"]
    );
    let figures = c
        .find(Locator::Css("#plan-figures"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        figures.contains("length")
            && figures.contains("least clearance")
            && figures.contains("largest curvature"),
        "{figures}"
    );
    shot(c, "09-planned.png").await;
    type_into(c, "#plan-name", "gui-planned").await;
    click(c, "#plan-save").await;
    wait_js(
        c,
        "return !!document.querySelector('#path-list [data-path=\"gui-planned\"]')",
        5.0,
        "the planned path listed",
    )
    .await;
    let authed =
        |m: &str, p: &str, b: Option<&str>| support::authed(&wa, &ward.token, m, p, b).json();
    let saved = authed("GET", "/api/paths/gui-planned", None);
    let flat = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .flat_map(|p| p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
            .collect()
    };
    let (a, b) = (
        flat(&saved["control_points"]),
        flat(&plan["control_points"]),
    );
    assert!(
        a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-9),
        "the library holds the previewed path: {saved} vs {}",
        plan["control_points"]
    );
    let body = json!({ "control_points": saved["control_points"] }).to_string();
    let curve = authed("POST", "/api/paths/preview", Some(&body));
    let through_door = curve["samples"].as_array().unwrap().iter().any(|p| {
        let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
        (5.6..=6.4).contains(&x) && (y - 2.575).abs() < 0.05
    });
    assert!(through_door, "the saved path misses the door: {curve}");
    let errors = js(c, "return window.cwaErrors").await;
    assert_eq!(errors, json!([]), "console errors on the ward");
}

/// `cwa serve`'s resume window, ms.
const RESUME_WINDOW_MS: f64 = 500.0;

/// The most the Wi-Fi-like link adds to a gap in the page's frames: a
/// 150 ms stall and 35 ms of delay, and a cycle, ms.
const WIFI_WORST_MS: f64 = 200.0;

/// Whether every `inhibited` state read while the stick was held has its
/// cause in the states read (`inhibit` names what armed it, and the
/// states show it happened):
///
/// * `link-gap`: a gap longer than the resume window in the same session
///   at or before it: reported as not resumed, or a state read with the
///   driver's last frame older than the window, or (`page_stalled`) the
///   page's own timer late enough, with the link's worst, to keep its
///   frames back that long;
/// * `new-session`: the seat was lost and taken again after this session
///   drove (a state read with nobody driving, or the session's gap count
///   starting again): the frames came too sparsely to keep the seat. The
///   first session never wants it: the touch lands at neutral.
///
/// Nothing else may hold the chair (no odometry goes stale in simulation).
fn inhibits_have_their_cause(seen: &[Value], page_stalled: bool) -> Result<(), String> {
    let (mut drove, mut lost_seat, mut beyond, mut count_before) = (false, false, false, 0);
    for s in seen {
        let gap = &s["link_gap"];
        let count = gap["count"].as_u64();
        if count.unwrap_or(0) < count_before || s["safety"] == "no-client" {
            // A new session: what the old one saw no longer counts.
            lost_seat |= drove;
            beyond = false;
        }
        count_before = count.unwrap_or(0);
        drove |= s["safety"] == "ok";
        let gap_ms = gap["ms"].as_f64().unwrap_or(0.0);
        if count.is_some() && (gap["resumed"] == false) != (gap_ms > RESUME_WINDOW_MS) {
            return Err(format!(
                "a gap of {gap_ms} ms said resumed = {}: {s}",
                gap["resumed"]
            ));
        }
        // A gap beyond the window, seen three ways: reported as not
        // resumed; a state read while the driver's last frame was older
        // than the window; or the page's own timer stalled that long (its
        // frames could not be sent). States are read every 20 ms or more
        // (later on a busy machine), so a gap's report may be overwritten
        // by the next gap's before it is read.
        let age_ms = s["stick"]["age_ms"].as_f64().unwrap_or(0.0);
        beyond |= (gap["resumed"] == false && gap_ms > RESUME_WINDOW_MS)
            || age_ms > RESUME_WINDOW_MS
            || (page_stalled && count.is_some_and(|c| c > 0));
        if s["safety"] != "inhibited" {
            continue;
        }
        match s["inhibit"].as_str() {
            Some("link-gap") if beyond => {}
            Some("new-session") if lost_seat => {}
            cause => {
                return Err(format!(
                    "inhibited for {cause:?} with no such cause in the states read (drove {drove}, seat lost {lost_seat}, a gap beyond the window {beyond}): {s}"
                ))
            }
        }
    }
    Ok(())
}

/// The states read, one short line each: time, safety, inhibit, gap.
fn timeline(seen: &[Value]) -> String {
    seen.iter()
        .map(|s| {
            format!(
                "{:.2} {} {} v={:.2} gap={}",
                s["t_s"].as_f64().unwrap_or(f64::NAN),
                s["safety"],
                s["inhibit"],
                s["v_mps"].as_f64().unwrap_or(f64::NAN),
                s["link_gap"]
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Processes that keep a core busy each while they live (stopped when
/// dropped): a loaded machine beside the test.
fn spinners(n: usize) -> Vec<support::Proc> {
    (0..n)
        .map(|_| {
            support::Proc(
                Command::new("sh")
                    .args(["-c", "while :; do :; done"])
                    .stdout(std::process::Stdio::null())
                    .spawn()
                    .unwrap(),
            )
        })
        .collect()
}

/// On a loaded machine (six spinning processes), with the page's traffic
/// through a Wi-Fi-like link (the impairment proxy: 20 ± 15 ms, a 150 ms
/// stall every 2 s): a touch and a drag in one motion drives, and while
/// the stick is held the page never shows `inhibited`; the stalls it went
/// through are said as the link's ("driving on"), and the force-feedback
/// window shows the stick the page holds beside the one applied.
///
/// The one exception, checked as such: when the machine keeps the frames
/// from the loop for longer than the resume window (the page's own 20 ms
/// timer that late, or the frames delayed on their way), the gap is real
/// and the chair may wait for the centre, but only for a cause the states
/// read show (`inhibit`: a gap beyond the window, or the seat lost to
/// frames too sparse and taken again), and the page must say that the
/// link was lost and what to do.
///
/// The page is loaded through the proxy, at its own address (127.0.0.2
/// on the server's port, named with `--allow-host`), so that its Host and
/// Origin are the server's own as the same-host rule wants.
#[tokio::test]
async fn the_page_drives_on_a_busy_machine_through_a_wifi_like_link() {
    use support::proxy::{Impairment, Proxy};
    let t0 = Instant::now();
    let dir = temp_dir("busy");
    let Some((_driver, port)) = chromedriver(&dir) else {
        let why = "chromium and chromedriver are not installed (apt-get install chromium chromium-driver)";
        assert!(
            std::env::var_os("CWA_REQUIRE_BROWSER").is_none(),
            "CWA_REQUIRE_BROWSER is set but {why}"
        );
        eprintln!("skipped: {why}");
        return;
    };
    // The proxy's port first; the server takes the same port on 127.0.0.1.
    let held = std::net::TcpListener::bind("127.0.0.2:0").unwrap();
    let p = held.local_addr().unwrap().port();
    drop(held);
    // A straight corridor 40 m long: nothing in the way of a long push.
    let corridor = dir.join("corridor.toml");
    std::fs::write(
        &corridor,
        "name = \"corridor\"\n[path]\ncontrol_points = [[0.0, 0.0], [20.0, 0.0], [40.0, 0.0]]\n[start]\nx_m = 1.0\ny_m = 0.0\n",
    )
    .unwrap();
    let served = support::serve_at(
        &dir,
        300.0,
        &format!("127.0.0.1:{p}"),
        &["--allow-host", "127.0.0.2", corridor.to_str().unwrap()],
    );
    let addr = served.http.clone();
    let proxy = Proxy::start_at(&format!("127.0.0.2:{p}"), &addr);
    proxy.set(Impairment::wifi());
    let token = served.token.clone();
    let _spin = spinners(6);
    let _browser_processes = support::ProfileGuard(dir.join("profile"));
    let c = browser(port, &dir.join("profile")).await;

    step(t0, "the page through the Wi-Fi-like link");
    c.goto(&format!("http://127.0.0.2:{p}/?token={token}"))
        .await
        .unwrap();
    wait_js(
        &c,
        "return window.cwaReady === true && !!window.cwa.st && !!document.querySelector('#drive-state')",
        30.0,
        "the page starts through the proxy",
    )
    .await;
    watch_what_the_page_shows(&c).await;
    step(t0, "touch and drag in one motion, held");
    let at = support::state(&addr, &token);
    touch_and_drag(&c, (9.0, 7.0), (0.0, -55.0), 200).await;
    let held = hold_the_drag(&c, &addr, &token).await;
    let seen = &held.seen;
    let shown: Vec<String> =
        serde_json::from_value(js(&c, "return window.cwaShown").await).unwrap();
    let late_ms = js(&c, "return window.cwaTimerLateMax")
        .await
        .as_f64()
        .unwrap_or(0.0);
    let last = support::state(&addr, &token);
    let moved = x_of(&last) - x_of(&at);
    let gaps = seen
        .iter()
        .filter_map(|s| s["link_gap"]["count"].as_u64())
        .max()
        .unwrap_or(0);
    let stale = seen.iter().filter(|s| s["safety"] == "stale").count();
    let v_max = seen.iter().map(v).fold(0.0, f64::max);
    let mut clients: Vec<String> = seen.iter().map(|s| s["client"].to_string()).collect();
    clients.dedup();
    eprintln!(
        "held on a busy machine through the Wi-Fi-like link: moved {moved:.2} m (at most {v_max:.2} m/s), {gaps} stale gaps, {stale} of {} states read stale, {} texts shown; the page's own 20 ms timer late by up to {late_ms:.0} ms; drivers in turn: {clients:?}",
        seen.len(),
        shown.len()
    );
    shot(&c, "10-busy-wifi-driving.png").await;
    drove_or_waited_for_a_cause(&held, &shown, late_ms, moved, gaps, &last);
    let text = c
        .find(Locator::Css("#ffw-values"))
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(text.contains("held") && text.contains("applied"), "{text}");
    release_stick(&c).await;
    let errors = js(&c, "return window.cwaErrors").await;
    assert_eq!(errors, json!([]), "console errors");
    c.close().await.unwrap();
}

/// Has the page record every text the badge and the drive state take, as
/// it shows them (`window.cwaShown`), and how late its own 20 ms timer
/// runs (`window.cwaTimerLateMax`).
async fn watch_what_the_page_shows(c: &Client) {
    js(
        c,
        "window.cwaShown = []; const seen = () => window.cwaShown.push(document.getElementById('safety').textContent + ' | ' + document.getElementById('drive-state').textContent);\n\
         for (const id of ['safety', 'drive-state']) new MutationObserver(seen).observe(document.getElementById(id), { childList: true, characterData: true, subtree: true });\n\
         window.cwaTimerLateMax = 0; let last = performance.now();\n\
         setInterval(() => { const n = performance.now(); window.cwaTimerLateMax = Math.max(window.cwaTimerLateMax, n - last - 20); last = n; }, 20);\n\
         return true",
    )
    .await;
}

/// What the states read while the drag was held show.
struct Held {
    /// Every state read.
    seen: Vec<Value>,
    /// The loop's time when the chair first moved.
    moving: Option<f64>,
    /// Whether the force-feedback window ever showed the stick held.
    ffw_held: bool,
}

/// Reads the state while the drag is held: driving (within 20 s), then
/// held for 5 s of the loop's time (two or three of the link's stalls).
async fn hold_the_drag(c: &Client, addr: &str, token: &str) -> Held {
    let t_state = |s: &Value| s["t_s"].as_f64().unwrap();
    let mut seen: Vec<Value> = Vec::new();
    let waited = Instant::now();
    let mut moving: Option<f64> = None;
    let mut ffw_held = false;
    let mut looked = Instant::now();
    loop {
        let s = support::state(addr, token);
        if moving.is_none() && v(&s) > 0.1 {
            moving = Some(t_state(&s));
        }
        let done = moving.is_some_and(|t| t_state(&s) - t > 5.0);
        seen.push(s);
        if done || (moving.is_none() && waited.elapsed().as_secs() > 20) {
            break;
        }
        // The page is looked at now and then (a look costs the page).
        if looked.elapsed() > Duration::from_millis(300) {
            looked = Instant::now();
            let ffw = js(c, "return window.cwa.ffwHeld").await;
            ffw_held |= ffw[0].as_f64().is_some_and(|fx| fx > 1.0);
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    Held {
        seen,
        moving,
        ffw_held,
    }
}

/// The verdict on the held drag: either it drove through the stalls and
/// the page said the link lost frames, or the chair waited for the centre
/// only for a cause seen in the states read, and the page said so.
fn drove_or_waited_for_a_cause(
    held: &Held,
    shown: &[String],
    late_ms: f64,
    moved: f64,
    gaps: u64,
    last: &Value,
) {
    let (seen, moving, ffw_held) = (&held.seen, held.moving, held.ffw_held);
    let inhibited: Vec<&Value> = seen.iter().filter(|s| s["safety"] == "inhibited").collect();
    let said_centre: Vec<&String> = shown
        .iter()
        .filter(|t| t.contains("inhibited") || t.contains("return to the centre"))
        .collect();
    // Whether the machine kept the page itself from running long enough
    // (its own 20 ms timer that late, plus the link's worst) for a gap
    // beyond the window: its frames could not be sent, the gap was real,
    // and the chair may rightly wait for the centre.
    let page_stalled = late_ms + WIFI_WORST_MS > RESUME_WINDOW_MS;
    let held_back = !inhibited.is_empty() || !said_centre.is_empty();
    if !held_back {
        // Never inhibited: it drove, through the stalls, and said so.
        assert!(
            moving.is_some() || page_stalled,
            "the drag does not drive: {last}"
        );
        assert!(
            gaps >= 1,
            "the link's stalls made no stale gap: nothing tested"
        );
        assert!(
            shown.iter().any(|t| t.contains("of frames; driving on")),
            "the page did not say the link lost frames: {shown:?}"
        );
        if moving.is_some() {
            assert!(moved > 0.5, "moved {moved} m in 5 s");
            assert!(ffw_held, "the force-feedback window shows the stick held");
        }
    } else {
        // Held back: only for what the documented rules hold the chair
        // for, each one seen in the states read, and said as the link's.
        if let Err(why) = inhibits_have_their_cause(seen, page_stalled) {
            panic!(
                "{why}; the page's timer late by up to {late_ms:.0} ms; the states read:\n{}",
                timeline(seen)
            );
        }
        eprintln!("the chair waited for the centre, each time for a cause seen in the states read");
        for t in shown.iter().filter(|t| t.contains("The link was lost for")) {
            assert!(
                t.starts_with("inhibited | ")
                    && t.ends_with("let the stick return to the centre to drive again."),
                "the page showed: {t}"
            );
        }
    }
}

fn x_of(s: &Value) -> f64 {
    s["pose"]["x_m"].as_f64().unwrap()
}
