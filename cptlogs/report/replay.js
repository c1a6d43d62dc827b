// The report's interactive replay: the slider's time t drives the Bokeh sources.
// Every number drawn comes from the replay model (JSON written by cptlogs); this file
// only picks, for a time t, the part of it that exists at t.  The page's state is
// window.cptlogsReplay (docs/report.md, "Interactive replay").
(function () {
  "use strict";

  // How many of the sorted times ts are <= t.
  function upto(ts, t) {
    let lo = 0, hi = ts.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid + 1; else hi = mid;
    }
    return lo;
  }

  function floats(values) {
    return Float64Array.from(values, (v) => (v === null ? NaN : v));
  }

  function lines(raw) {
    return {t: floats(raw.t), x: floats(raw.x), y: floats(raw.y)};
  }

  // The lines up to t, ending at the point interpolated at t inside a run.
  function prefix(line, t) {
    const k = upto(line.t, t);
    const n = line.t.length;
    const x = new Float64Array(k + 1), y = new Float64Array(k + 1);
    x.set(line.x.subarray(0, k));
    y.set(line.y.subarray(0, k));
    x[k] = NaN; y[k] = NaN;
    if (k > 0 && k < n && !isNaN(line.x[k - 1]) && !isNaN(line.x[k])) {
      const f = (t - line.t[k - 1]) / (line.t[k] - line.t[k - 1] || 1);
      x[k] = line.x[k - 1] + f * (line.x[k] - line.x[k - 1]);
      y[k] = line.y[k - 1] + f * (line.y[k] - line.y[k - 1]);
    }
    // The last point drawn, [x, y, t] (none before the line starts or at a break).
    const end = isNaN(x[k]) ? k - 1 : k;
    const last = end >= 0 && !isNaN(x[end])
      ? [x[end], y[end], end === k ? t : line.t[k - 1]] : null;
    return {x: x, y: y, last: last};
  }

  function fmt(v, digits) { return v === null || v === undefined ? "n/a" : v.toFixed(digits); }

  // A posterior layer's maps: the levels of snapshot k as log10(p / p_max) (NaN: none),
  // the Bokeh image of it, made once per snapshot when first drawn.
  function posteriorMaps(layer, bytes) {
    const S = layer.snapshots, made = new Map();
    const nd = Bokeh.require("core/util/ndarray");
    const step = layer.decades / (layer.top_level - 1);
    function image(k) {
      if (!made.has(k)) {
        const n = S.w[k] * S.h[k], v = new Float64Array(n);
        for (let i = 0; i < n; i++) {
          const level = bytes[S.offset[k] + i];
          v[i] = level === 0 ? NaN : (level - 1) * step - layer.decades;
        }
        made.set(k, nd.ndarray(v, {shape: [S.h[k], S.w[k]]}));
      }
      return made.get(k);
    }
    return {t: floats(S.t_eval_s), image: image, S: S};
  }

  function start(model, doc, views, bytes) {
    const meta = model.meta;
    const found = new Map();
    const get = (name) => {
      if (!found.has(name)) found.set(name, doc.get_model_by_name(name));
      return found.get(name);
    };
    const tracks = Object.keys(model.track).map((mode) =>
      ({line: lines(model.track[mode]), source: get("track-" + mode), n: -1, moving: false}));
    const hits = {line: lines(model.hits), source: get("hits"), n: -1, moving: false};
    const L = model.lcdps, E = model.evaluations;
    const tEval = floats(E.t_eval_s), tLast = floats(L.t_last_s);
    const tEvents = floats(model.events.t_s);
    const flowT = floats(model.flow.t_s);
    const spans = ["chem", "flow", "mode", "r"].map((n) => get("cursor-" + n)).filter(Boolean);
    const el = (id) => document.getElementById(id);
    const slider = el("replay-slider"), clock = el("replay-time");
    const status = el("replay-status"), cursor = el("replay-cursor");
    const state = {t: NaN, lcdps: [], evaluation: null, held: [], members: [], box: null,
                   r_m: null, declared: false, event: -1, playing: false, speed: 1,
                   lastRedrawMs: NaN, readyMs: NaN, ready: false, others: [],
                   snapshots: []};
    // Every declarer's posterior layer (null for none): 0 the primary, k the k-th other.
    const posteriors = [model.posterior, ...model.others.map((o) => o.posterior)].map(
      (layer, k) => (layer ? {maps: posteriorMaps(layer, bytes[k]), source: get("posterior-" + k),
                              drawn: -2} : null));
    const others = model.others.map((o, i) => ({
      o: o, k: i + 1, tLast: floats(o.lcdps.t_last_s), tEval: floats(o.evaluations.t_eval_s),
      drawn: null, line: el("replay-layer-" + (i + 1))}));

    function utc(t) {
      const t0 = Date.parse(meta.t0_utc.slice(0, 23) + "Z");
      return new Date(t0 + t * 1000).toISOString();
    }

    function set(name, data) { get(name).data = data; }

    // Redraw a line only when its part up to t changed.
    function drawLine(item, t) {
      const p = prefix(item.line, t);
      const moving = !isNaN(p.x[p.x.length - 1]);
      if (p.x.length !== item.n || moving || item.moving) {
        item.source.data = {x: p.x, y: p.y};
        item.n = p.x.length; item.moving = moving;
      }
      return p.last;
    }

    // The LCDPs formed, the declarer's state at evaluation ev and the declared source.
    function drawDeclarer(nL, ev, declared) {
      const held = ev === null ? [] : (E.held ? E.held[ev] : []);
      const members = ev === null || !E.members ? [] : E.members[ev];
      const box = ev === null || !E.box ? null : E.box[ev];
      const visible = [...Array(nL).keys()];
      set("lcdps", {
        x: visible.map((i) => L.x_m[i]), y: visible.map((i) => L.y_m[i]),
        n: visible.map((i) => String(L.n[i])), t_last: visible.map((i) => L.t_last_s[i]),
        utc: visible.map((i) => L.utc[i]), f_dir: visible.map((i) => L.f_dir_deg[i]),
        rank: visible.map((i) => (held.includes(i) ? String(held.indexOf(i) + 1) + " of "
                                  + held.length : "not held")),
        in_box: visible.map((i) => (members.includes(i) ? "yes" : "no")),
      });
      const shown = (ids) => ({x: ids.map((i) => L.x_m[i]), y: ids.map((i) => L.y_m[i])});
      set("held", shown(held.filter((i) => i < nL)));
      set("members", shown(members));
      if (box) {
        const top = box.reduce((a, c) => (c[1] > a[1] ? c : a));
        set("box", {x: box.map((c) => c[0]), y: box.map((c) => c[1])});
        set("box-label", {x: [top[0]], y: [top[1]], text: [
          "R " + fmt(E.r_m[ev], 2) + " m " + (E.declared[ev] ? "<=" : ">") + " eps "
          + meta.params.eps_m + " m"]});
      } else {
        set("box", {x: [], y: []});
        set("box-label", {x: [], y: [], text: []});
      }
      const dec = meta.declared;
      set("declared", declared ? {x: [dec.x_m], y: [dec.y_m]} : {x: [], y: []});
      set("estimate", estimate(E, ev));
      Object.assign(state, {lcdps: visible, evaluation: ev, held: held, members: members,
                            box: box, r_m: ev === null || !E.r_m ? null : E.r_m[ev],
                            declared: declared});
    }

    // The estimate of evaluation ev of the evaluations E (none before the first or NaN).
    function estimate(E, ev) {
      return ev === null || E.est_x_m[ev] === null ? {x: [], y: []}
        : {x: [E.est_x_m[ev]], y: [E.est_y_m[ev]]};
    }

    // Declarer k's posterior map at t: the last snapshot at or before t.
    function drawPosterior(k, t) {
      const p = posteriors[k];
      if (!p) return null;
      const i = upto(p.maps.t, t) - 1;
      if (i !== p.drawn) {
        const S = p.maps.S;
        p.source.data = i < 0 ? {image: [], x: [], y: [], dw: [], dh: []}
          : {image: [p.maps.image(i)], x: [S.x_m[i]], y: [S.y_m[i]], dw: [S.dw_m[i]],
             dh: [S.dh_m[i]]};
        p.drawn = i;
      }
      return i < 0 ? null : i;
    }

    // Another declarer at t: its LCDPs formed, its estimate and its declared source.
    function drawOther(d, t) {
      const o = d.o, E = o.evaluations;
      const nL = upto(d.tLast, t), k = upto(d.tEval, t) - 1;
      const ev = k >= 0 ? k : null;
      const declared = o.declared !== null && t >= o.declared.t_s;
      const key = nL + "/" + ev + "/" + declared;
      if (key !== d.drawn) {
        set("d" + d.k + "-lcdps", {x: o.lcdps.x_m.slice(0, nL), y: o.lcdps.y_m.slice(0, nL)});
        set("d" + d.k + "-estimate", estimate(E, ev));
        set("d" + d.k + "-declared", declared ? {x: [o.declared.x_m], y: [o.declared.y_m]}
          : {x: [], y: []});
        d.line.textContent = (o.lcdps.t_last_s.length ? nL + " LCDPs formed; " : "")
          + (ev === null ? "no evaluation yet" : "evaluation " + (ev + 1) + " at "
             + E.t_eval_s[ev].toFixed(2) + " s" + (E.mass ? ", mass " + fmt(E.mass[ev], 3)
               : "") + (E.declared[ev] ? ", declares" : ", no declaration"))
          + (declared ? "; declared at " + o.declared.t_s.toFixed(2) + " s" : "");
        d.drawn = key;
      }
      return {lcdps: nL, evaluation: ev, declared: declared};
    }

    let drawn = null;
    function redraw(t) {
      const began = performance.now();
      state.t = t;
      let vehicle = null;
      for (const tr of tracks) {
        const last = drawLine(tr, t);
        if (last && (!vehicle || last[2] >= vehicle[2])) vehicle = last;
      }
      drawLine(hits, t);
      const nL = upto(tLast, t), k = upto(tEval, t) - 1;
      const ev = k >= 0 ? k : null;
      const declared = meta.declared !== null && t >= meta.declared.t_s;
      const key = nL + "/" + ev + "/" + declared;
      if (key !== drawn) { drawDeclarer(nL, ev, declared); drawn = key; }
      state.others = others.map((d) => drawOther(d, t));
      state.snapshots = posteriors.map((p, k) => drawPosterior(k, t));
      set("vehicle", vehicle ? {x: [vehicle[0]], y: [vehicle[1]]} : {x: [], y: []});
      const f = upto(flowT, t) - 1;
      const arrow = get("flow-arrow");
      if (vehicle && f >= 0) {
        const s = meta.arrow_m_per_mps;
        arrow.data = {x0: [vehicle[0]], y0: [vehicle[1]],
                      x1: [vehicle[0] + s * model.flow.east_mps[f]],
                      y1: [vehicle[1] + s * model.flow.north_mps[f]]};
      } else {
        arrow.data = {x0: [], y0: [], x1: [], y1: []};
      }
      for (const span of spans) span.location = t;
      state.event = upto(tEvents, t) - 1;
      slider.value = String(t);
      clock.textContent = "t " + t.toFixed(2) + " s (" + utc(t) + ")";
      const evText = ev === null ? "no evaluation yet" : "evaluation " + (ev + 1) + " at "
        + E.t_eval_s[ev].toFixed(2) + " s: " + (E.r_m ? (E.r_m[ev] !== null
          ? "R " + E.r_m[ev].toFixed(2) + " m, eps " + meta.params.eps_m + " m, "
          : "not evaluated, ") : "") + (E.declared[ev] ? "declares" : "no declaration");
      const at = state.event >= 0 && tEvents[state.event] === t
        ? "; event: " + model.events.kinds[state.event] : "";
      const own = el("replay-layer-0");
      if (own) own.textContent = evText + (state.declared ? "; declared at "
                                           + meta.declared.t_s.toFixed(2) + " s" : "");
      const snap = state.snapshots[0], post = posteriors[0];
      const postText = snap === null || snap === undefined ? "" : "; posterior of evaluation "
        + (post.maps.S.evaluation[snap] + 1) + " (" + post.maps.S.t_eval_s[snap].toFixed(2)
        + " s)" + (E.mass ? ", mass " + fmt(E.mass[post.maps.S.evaluation[snap]], 3)
                   + " within " + meta.params.radius_m + " m of its mode" : "");
      status.textContent = (L.n.length || !E.mass ? nL + " LCDPs formed; " : "") + evText
        + postText
        + (state.declared ? "; declared source shown" : "") + at;
      flowText(f);
      state.lastRedrawMs = performance.now() - began;
    }

    function flowText(f) {
      el("replay-flow").textContent = f < 0 ? "" : "flow " + model.flow.speed_mps[f].toFixed(2)
        + " m/s toward " + model.flow.dir_deg[f].toFixed(0) + " deg";
    }

    function setTime(t) {
      const clamped = Math.min(Math.max(Number(t), meta.t_start_s), meta.t_end_s);
      redraw(clamped);
      return state.t;
    }

    function step(direction) {
      const i = direction > 0 ? upto(tEvents, state.t)
        : upto(tEvents, state.t - 1e-9) - 1;
      if (i >= 0 && i < tEvents.length) setTime(tEvents[i]);
      return state.t;
    }

    let last = null;
    function tick(now) {
      if (!state.playing) return;
      if (last !== null) {
        const t = state.t + (now - last) / 1000 * state.speed;
        setTime(t);
        if (t >= meta.t_end_s) { pause(); return; }
      }
      last = now;
      requestAnimationFrame(tick);
    }
    function play() {
      if (state.t >= meta.t_end_s) setTime(meta.t_start_s);
      state.playing = true; last = null;
      el("replay-play").textContent = "Pause";
      requestAnimationFrame(tick);
    }
    function pause() { state.playing = false; el("replay-play").textContent = "Play"; }

    function pointer(x, y) {
      const g = meta.latlon;
      if (!g) { cursor.textContent = "cursor x " + x.toFixed(2) + " m, y " + y.toFixed(2) + " m"; return; }
      const dx = x - g.x_m, dy = y - g.y_m;
      const lat = g.lat + g.dlat_dx * dx + g.dlat_dy * dy;
      const lon = g.lon + g.dlon_dx * dx + g.dlon_dy * dy;
      cursor.textContent = "cursor lat " + lat.toFixed(7) + ", lon " + lon.toFixed(7)
        + " (x " + x.toFixed(2) + " m, y " + y.toFixed(2) + " m)";
    }

    // Page coordinates (CSS px) of the point x, y of the map (m) or of the time series
    // plot ("chem", "flow", "mode", "r": x in s): for hovering and clicking in tests.
    function screenXY(x, y, plot) {
      const view = views.get_one(get(!plot || plot === "map" ? "map" : "series-" + plot));
      const box = view.canvas_view.el.getBoundingClientRect();
      return [box.left + view.frame.x_scale.compute(x), box.top + view.frame.y_scale.compute(y)];
    }

    // Zoom the map on the SIZ box at t (the validity circle's size around it at least),
    // keeping the map's scale equal in x and y; the map's reset tool zooms out again.
    function zoomBox() {
      const box = state.box;
      if (!box) return;
      const map = get("map"), frame = views.get_one(map).frame.bbox;
      const xs = box.map((c) => c[0]), ys = box.map((c) => c[1]);
      const cx = (Math.min(...xs) + Math.max(...xs)) / 2;
      const cy = (Math.min(...ys) + Math.max(...ys)) / 2;
      const half = Math.max(1.2 * meta.valid_radius_m, 3 * (state.r_m || 0));
      const wide = half * frame.width / frame.height;
      map.x_range.setv({start: cx - wide, end: cx + wide});
      map.y_range.setv({start: cy - half, end: cy + half});
    }

    slider.min = String(meta.t_start_s); slider.max = String(meta.t_end_s);
    slider.addEventListener("input", () => setTime(slider.value));
    el("replay-prev").addEventListener("click", () => step(-1));
    el("replay-zoom").addEventListener("click", zoomBox);
    el("replay-next").addEventListener("click", () => step(1));
    el("replay-play").addEventListener("click", () => (state.playing ? pause() : play()));
    el("replay-speed").addEventListener("change", (e) => { state.speed = Number(e.target.value); });
    // A declarer's checkbox shows or hides its layers (and their legend entries).
    for (const box of document.querySelectorAll("#replay-layers input[data-names]")) {
      box.addEventListener("change", () => {
        for (const name of JSON.parse(box.dataset.names)) {
          for (const n of [name, name.replace(/^layer-/, "entry-")]) {
            const m = get(n);
            if (m) m.visible = box.checked;
          }
        }
      });
    }
    document.addEventListener("keydown", (e) => {
      if (e.key !== "ArrowLeft" && e.key !== "ArrowRight") return;
      if (e.target && e.target.tagName === "SELECT") return;
      e.preventDefault();
      step(e.key === "ArrowRight" ? 1 : -1);
    });
    Object.assign(state, {setTime: setTime, step: step, play: play, pause: pause,
                          pointer: pointer, screenXY: screenXY, zoomBox: zoomBox, events: model.events});
    window.cptlogsReplay = state;
    setTime(dec0(meta));
    state.readyMs = performance.now();
    state.ready = true;
    document.getElementById("cptlogs-replay").dataset.ready = "true";
  }

  function dec0(meta) { return meta.declared ? meta.declared.t_s : meta.t_end_s; }

  // Base64 text of gzipped bytes, inflated.
  async function inflate(text) {
    const packed = atob(text);
    const bytes = new Uint8Array(packed.length);
    for (let i = 0; i < packed.length; i++) bytes[i] = packed.charCodeAt(i);
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Uint8Array(await new Response(stream).arrayBuffer());
  }

  // Bokeh's library, inlined gzipped and base64-encoded: inflate it and run it.
  async function loadBokeh() {
    const bytes = await inflate(document.getElementById("cptlogs-bokeh").textContent);
    (0, eval)(new TextDecoder().decode(bytes));
  }

  async function main() {
    if (!window.Bokeh) await loadBokeh();
    Bokeh.set_log_level("warn");
    const model = JSON.parse(document.getElementById("cptlogs-replay-model").textContent);
    const item = JSON.parse(document.getElementById("cptlogs-replay-item").textContent);
    const views = await Bokeh.embed.embed_item(item, "cptlogs-replay-plot");
    const layers = [model.posterior, ...model.others.map((o) => o.posterior)];
    const bytes = await Promise.all(layers.map((l) => (l ? inflate(l.data) : null)));
    start(model, Bokeh.documents[Bokeh.documents.length - 1], views, bytes);
  }

  main().catch((err) => console.error("cptlogs replay: " + err));
})();
