//! The animated predicted lift: an inline SVG stick figure with the box, the ground reaction
//! at the ZMP and the foot support region, driven by a little vanilla JavaScript over the
//! frames embedded as JSON (play/pause and a scrubber).

use super::page::js;
use super::PredictionReport;
use crate::dynamics::BodyPoints;
use crate::report::held_box::HeldBox;

/// One frame of the animation: the body's points, the ground reaction and the ZMP.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnimationFrame {
    /// Time, s.
    pub t_s: f64,
    /// Joint and landmark positions, `[z, y]`, m.
    pub points: BodyPoints,
    /// Ground reaction on the feet, `[horizontal, vertical]`, N.
    pub grf_n: [f64; 2],
    /// Zero-moment point, forward of the ankle, m.
    pub zmp_m: f64,
}

/// `f` of each item, joined by commas.
fn joined<T>(items: &[T], f: impl Fn(&T) -> String) -> String {
    items.iter().map(f).collect::<Vec<_>>().join(",")
}

/// The points the animation draws, in the order its script indexes them.
fn animated_points(b: &BodyPoints) -> [[f64; 2]; 9] {
    [
        b.hip, b.shoulder, b.elbow, b.hand, b.knee, b.ankle, b.mtp, b.toe, b.heel,
    ]
}

/// The animation's data as JSON: times, points per frame (hip, shoulder, elbow, hand, knee,
/// ankle, mtp, toe, heel as z,y pairs), GRF, ZMP, FSR, the box (depth, height, grip height),
/// body weight.
pub(super) fn animation_json(r: &PredictionReport) -> String {
    let frames = &r.frames;
    let t = joined(frames, |f| js(f.t_s, 4));
    let p = joined(frames, |f| {
        let xy = |p: &[f64; 2]| format!("{},{}", js(p[0], 4), js(p[1], 4));
        format!("[{}]", joined(&animated_points(&f.points), xy))
    });
    let grf = joined(frames, |f| {
        format!("[{},{}]", js(f.grf_n[0], 1), js(f.grf_n[1], 1))
    });
    let zmp = joined(frames, |f| js(f.zmp_m, 4));
    // The box as the rows hold it (HeldBox): the hand is at `grip` above its bottom.
    let held = HeldBox::of(&r.task.box_);
    format!(
        "{{\"t\":[{t}],\"p\":[{p}],\"grf\":[{grf}],\"zmp\":[{zmp}],\"fsr\":[{},{}],\"box\":{{\"depth\":{},\"height\":{},\"grip\":{}}},\"bw\":{}}}",
        js(r.fsr_m.0, 4),
        js(r.fsr_m.1, 4),
        js(held.depth_m, 4),
        js(held.height_m, 4),
        js(held.grip_height_m, 4),
        js(r.body_weight_n, 1)
    )
}

/// The world box the animation shows: every point, the box and the GRF arrow, with a margin;
/// `(z_min, y_min, z_max, y_max)`, m.
pub(super) fn animation_bounds(r: &PredictionReport) -> (f64, f64, f64, f64) {
    let (mut z0, mut y0, mut z1, mut y1) = (r.fsr_m.0.min(-0.2), 0.0f64, r.fsr_m.1, 1.0f64);
    let held = HeldBox::of(&r.task.box_);
    let scale = 0.5 / r.body_weight_n.max(1.0);
    for f in &r.frames {
        let b = &f.points;
        for p in animated_points(b) {
            if p[0].is_finite() && p[1].is_finite() {
                z0 = z0.min(p[0]);
                z1 = z1.max(p[0]);
                y0 = y0.min(p[1]);
                y1 = y1.max(p[1]);
            }
        }
        // The box at the hand, the head above the shoulder.
        if held.is_drawn() && b.hand.iter().all(|v| v.is_finite()) {
            for c in held.corners_at(b.hand) {
                z0 = z0.min(c[0]);
                z1 = z1.max(c[0]);
                y0 = y0.min(c[1]);
                y1 = y1.max(c[1]);
            }
        }
        y1 = y1.max(b.shoulder[1] + 0.3);
        if f.grf_n[0].is_finite() && f.grf_n[1].is_finite() {
            let tip = f.zmp_m + scale * f.grf_n[0];
            z0 = z0.min(tip);
            z1 = z1.max(tip);
            y1 = y1.max(scale * f.grf_n[1]);
        }
    }
    let m = 0.15;
    (z0 - m, y0 - 0.05, z1 + m, y1 + m)
}

pub(super) const ANIMATION_JS: &str = r#"
(function () {
  var D = JSON.parse(document.getElementById('anim-data').textContent);
  var n = D.t.length, cur = 0, playing = false, timer = null, playT = 0, advanced = 0;
  var root = document.getElementById('anim');
  var btn = document.getElementById('play'), scrub = document.getElementById('scrub');
  var readout = document.getElementById('time');
  function el(id) { return document.getElementById(id); }
  function P(k, j) { return [D.p[k][2 * j], -D.p[k][2 * j + 1]]; }
  function pts(k, idx) { return idx.map(function (j) { var p = P(k, j); return p[0].toFixed(4) + ',' + p[1].toFixed(4); }).join(' '); }
  function draw(k) {
    cur = k;
    el('trunk').setAttribute('points', pts(k, [0, 1]));
    el('arm').setAttribute('points', pts(k, [1, 2, 3]));
    el('leg').setAttribute('points', pts(k, [0, 4, 5, 6, 7]));
    el('foot').setAttribute('points', pts(k, [5, 8, 6]));
    var hip = P(k, 0), sh = P(k, 1), dz = sh[0] - hip[0], dy = sh[1] - hip[1], L = Math.sqrt(dz * dz + dy * dy) || 1;
    el('head').setAttribute('cx', (sh[0] + 0.13 * dz / L).toFixed(4));
    el('head').setAttribute('cy', (sh[1] + 0.13 * dy / L).toFixed(4));
    // The box: depth × height, centred forward on the hands, its bottom grip below them (y is
    // flipped: the rectangle's top edge is at −(hand height − grip + height)).
    var h = P(k, 3), B = D.box;
    el('box').setAttribute('x', (h[0] - B.depth / 2).toFixed(4));
    el('box').setAttribute('y', (h[1] + B.grip - B.height).toFixed(4));
    var z = D.zmp[k], g = D.grf[k], s = 0.5 / D.bw;
    if (z !== null && g[0] !== null && g[1] !== null) {
      el('grf').setAttribute('x1', z.toFixed(4)); el('grf').setAttribute('y1', '0');
      el('grf').setAttribute('x2', (z + s * g[0]).toFixed(4)); el('grf').setAttribute('y2', (-s * g[1]).toFixed(4));
      el('zmp').setAttribute('cx', z.toFixed(4));
    }
    readout.textContent = 't = ' + D.t[k].toFixed(2) + ' s';
    scrub.value = String(k);
    root.setAttribute('data-frame', String(k));
  }
  function nearest(t) {
    var k = 0; while (k < n - 1 && D.t[k + 1] <= t) { k++; } return k;
  }
  function tick() {
    playT += 0.033;
    var T = D.t[n - 1];
    if (playT > T + 0.3) { playT = 0; }
    var k = nearest(Math.min(playT, T));
    if (k !== cur) { advanced++; root.setAttribute('data-frames-advanced', String(advanced)); }
    draw(k);
  }
  function play() { if (playing) return; playing = true; playT = D.t[cur]; btn.textContent = 'Pause'; root.setAttribute('data-playing', '1'); timer = setInterval(tick, 33); }
  function pause() { playing = false; btn.textContent = 'Play'; root.setAttribute('data-playing', '0'); if (timer) { clearInterval(timer); timer = null; } }
  btn.addEventListener('click', function () { if (playing) pause(); else play(); });
  scrub.addEventListener('input', function () { pause(); draw(parseInt(scrub.value, 10)); });
  scrub.max = String(n - 1);
  draw(0);
  root.setAttribute('data-frame-count', String(n));
  root.setAttribute('data-frames-advanced', '0');
  if (location.hash === '#autoplay') play();
  document.documentElement.setAttribute('data-js-ready', '1');
})();
"#;

pub(super) fn animation_html(r: &PredictionReport) -> String {
    let (z0, y0, z1, y1) = animation_bounds(r);
    let (w, h) = (z1 - z0, y1 - y0);
    let held = HeldBox::of(&r.task.box_);
    let (d, bh) = (held.depth_m, held.height_m);
    format!(
        r##"<div id="anim" data-frame="0">
<svg id="anim-svg" viewBox="{:.4} {:.4} {:.4} {:.4}" xmlns="http://www.w3.org/2000/svg" role="img" aria-label="Animated stick figure of the predicted lift">
<defs><marker id="arrowhead" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="5" markerHeight="5" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#d55e00"/></marker></defs>
<line x1="{:.4}" y1="0" x2="{:.4}" y2="0" stroke="#785f46" stroke-width="0.012"/>
<line id="fsr" x1="{:.4}" y1="0.008" x2="{:.4}" y2="0.008" stroke="#009e73" stroke-width="0.016"/>
<rect id="box" x="0" y="0" width="{d:.4}" height="{bh:.4}" fill="#e69f00" fill-opacity="0.35" stroke="#a86f00" stroke-width="0.008"/>
<polyline id="leg" fill="none" stroke="#1d1d1f" stroke-width="0.03" stroke-linecap="round" stroke-linejoin="round"/>
<polyline id="foot" fill="none" stroke="#1d1d1f" stroke-width="0.02" stroke-linejoin="round"/>
<polyline id="trunk" fill="none" stroke="#1d1d1f" stroke-width="0.045" stroke-linecap="round"/>
<polyline id="arm" fill="none" stroke="#0072b2" stroke-width="0.025" stroke-linecap="round" stroke-linejoin="round"/>
<circle id="head" r="0.1" fill="#fff" stroke="#1d1d1f" stroke-width="0.02"/>
<line id="grf" stroke="#d55e00" stroke-width="0.015" marker-end="url(#arrowhead)"/>
<circle id="zmp" cy="0" r="0.018" fill="#d55e00"/>
</svg>
<div class="controls"><button id="play" type="button">Play</button><input id="scrub" type="range" min="0" max="0" step="1" value="0" aria-label="time"><span id="time">t = 0.00 s</span></div>
<p class="legend"><span><i class="sw" style="background:#1d1d1f"></i>body</span><span><i class="sw" style="background:#0072b2"></i>arms</span><span><i class="sw" style="background:#e69f00"></i>box ({d:.2} m deep, {bh:.2} m high, held {:.2} m above its bottom)</span><span><i class="sw" style="background:#d55e00"></i>ground reaction at the ZMP (0.5 m = body weight)</span><span><i class="sw" style="background:#009e73"></i>foot support region</span></p>
<script type="application/json" id="anim-data">{}</script>
</div>"##,
        z0,
        -y1,
        w,
        h,
        z0,
        z1,
        r.fsr_m.0,
        r.fsr_m.1,
        held.grip_height_m,
        animation_json(r)
    )
}
