// crest scope: polls the JSON endpoints of the server that served this page and draws them with
// Chart.js (served by crest too). window.crestScope holds what the charts show, for tests and for
// the browser's console.
'use strict';

const scope = (window.crestScope = { updates: 0, started: performance.now(), charts: {}, last: {} });
const colours = { r: '#1f77b4', y: '#d62728', e: '#2ca02c', u: '#9467bd', s: '#1f77b4', t: '#d62728', l: '#2ca02c' };
// The run's tuning token, from the address crest launch --scope ... --tune printed (?token=...).
const scopeToken = new URLSearchParams(window.location.search).get('token') || '';

// 1.2e-6 -> "1.2 µ": engineering notation for axis ticks, values stay in SI units. As a tick
// callback (ticks given), a value that is zero to the ticks' resolution is "0".
function eng(v, index, ticks) {
  if (ticks && ticks.length > 1 && Math.abs(v) < 1e-6 * Math.abs(ticks[1].value - ticks[0].value)) return '0';
  if (v === 0 || !isFinite(v)) return String(v);
  const prefixes = { '-12': 'p', '-9': 'n', '-6': 'µ', '-3': 'm', '0': '', '3': 'k', '6': 'M' };
  const e = Math.max(-12, Math.min(6, 3 * Math.floor(Math.log10(Math.abs(v)) / 3)));
  return +(v / Math.pow(10, e)).toPrecision(3) + ' ' + prefixes[String(e)];
}

// config: Chart.js's {type, data, options}; the options here are the base every chart shares.
function chart(id, config) {
  const base = {
    animation: false, responsive: true, maintainAspectRatio: false, parsing: false, normalized: true,
    plugins: { legend: { display: true, labels: { boxWidth: 14 } }, tooltip: { enabled: true } },
    elements: { point: { radius: 0 }, line: { borderWidth: 1.5 } },
  };
  const options = Object.assign(base, config.options);
  options.plugins = Object.assign({}, base.plugins, (config.options || {}).plugins);
  const c = new Chart(document.getElementById(id), Object.assign({}, config, { options }));
  scope.charts[id.replace('chart-', '')] = c;
  return c;
}

// Seconds with as many decimals as the tick spacing needs (0.6215, 0.6220, ...).
function timeTick(v, index, ticks) {
  const step = ticks.length > 1 ? Math.abs(ticks[1].value - ticks[0].value) : 1;
  return v.toFixed(Math.max(0, Math.min(6, Math.ceil(-Math.log10(step)))));
}

function strip(id, title, series) {
  return chart(id, {
    type: 'line',
    data: { datasets: series },
    options: {
      scales: {
        x: { type: 'linear', title: { display: id === 'chart-effort', text: 'time (s)' },
             ticks: { maxTicksLimit: 8, callback: timeTick } },
        y: { title: { display: true, text: title }, ticks: { callback: eng } },
      },
    },
  });
}

const line = (label, colour, dash) => ({ label, data: [], borderColor: colour, backgroundColor: colour, borderDash: dash || [], pointRadius: 0 });
const markers = (label, colour) => ({ label, data: [], type: 'scatter', showLine: false, pointStyle: 'triangle', pointRadius: 4, borderColor: colour, backgroundColor: colour });

strip('chart-position', 'position (m)', [line('r', colours.r, [6, 3]), line('y', colours.y)]);
strip('chart-error', 'e (m)', [line('e', colours.e)]);
strip('chart-effort', 'u', [line('u', colours.u), markers('reset', '#000')]);

function frequencyChart(id, title, log) {
  return chart(id, {
    type: 'line',
    data: { datasets: [] },
    options: {
      scales: {
        x: { type: 'logarithmic', title: { display: id === 'chart-coherence', text: 'frequency (Hz)' },
             ticks: { callback: (v) => (Math.log10(v) % 1 === 0 ? eng(v) + 'Hz' : '') } },
        y: { type: log ? 'logarithmic' : 'linear', title: { display: true, text: title } },
      },
      plugins: { legend: { display: id === 'chart-magnitude' } },
    },
  });
}
frequencyChart('chart-magnitude', 'magnitude (dB)');
frequencyChart('chart-phase', 'phase (deg, unwrapped)');
frequencyChart('chart-coherence', 'coherence');
chart('chart-nyquist', {
  type: 'scatter',
  data: { datasets: [] },
  options: {
    scales: { x: { type: 'linear', min: -4, max: 2, title: { display: true, text: 'Re L' } },
              y: { type: 'linear', min: -3, max: 3, title: { display: true, text: 'Im L' } } },
  },
});

async function get(path) {
  const r = await fetch(path, { cache: 'no-store' });
  if (!r.ok) throw new Error(path + ': HTTP ' + r.status);
  return r.json();
}

let info = null;
const windowSelect = document.getElementById('window');

function drawSignals(s) {
  scope.last.signals = s;
  const fs = s.sample_rate_hz;
  const pts = (v) => s.k.map((k, i) => ({ x: k / fs, y: v[i] }));
  const c = scope.charts;
  c.position.data.datasets[0].data = pts(s.r);
  c.position.data.datasets[1].data = pts(s.y);
  c.error.data.datasets[0].data = pts(s.e);
  c.effort.data.datasets[0].data = pts(s.u);
  c.effort.data.datasets[1].data = s.resets.map((k, i) => ({ x: k / fs, y: s.reset_u[i] }));
  const span = Number(windowSelect.value);
  const end = s.next_k / fs;
  for (const name of ['position', 'error', 'effort']) {
    c[name].options.scales.x.min = Math.max(0, end - span);
    c[name].options.scales.x.max = Math.max(end, span);
    c[name].update('none');
  }
  document.getElementById('next-k').textContent = s.next_k;
  document.getElementById('decimation').textContent =
    (s.every > 1 ? 'every ' + s.every + 'th sample, ' : 'every sample, ') + s.resets_in_window + ' resets';
}

function cell(text, bad) {
  const td = document.createElement('td');
  td.textContent = text;
  if (bad) td.className = 'bad';
  return td;
}

function drawStatus(st) {
  scope.last.status = st;
  const body = document.querySelector('#status tbody');
  body.replaceChildren();
  const errors = [];
  for (const c of st.components) {
    const tr = document.createElement('tr');
    tr.dataset.component = c.name;
    tr.appendChild(cell(c.name));
    if (!c.heard) {
      tr.appendChild(cell('not heard from', true));
    } else {
      tr.appendChild(cell(c.state, c.state === 'FAILED' || c.state === 'silent'));
      tr.appendChild(cell(c.samples));
      tr.appendChild(cell(Math.round(c.rate_hz)));
      tr.appendChild(cell(c.late, c.late > 0));
      tr.appendChild(cell(c.missed_deadlines, c.missed_deadlines > 0));
      tr.appendChild(cell(c.sequence_gaps, c.sequence_gaps > 0));
      tr.appendChild(cell(c.dropped, c.dropped > 0));
      tr.appendChild(cell(c.trips, c.trips > 0));
      tr.appendChild(cell(c.step_time_last_us.toFixed(1)));
      if (c.last_error) errors.push(c.name + ': ' + c.last_error);
    }
    body.appendChild(tr);
  }
  document.getElementById('errors').textContent = errors.join(' · ');
  document.getElementById('arrival').textContent = Math.round(st.samples_per_s) + ' samples/s';
}

function drawFrequency(f) {
  scope.last.frequency = f;
  document.getElementById('fr-count').textContent = f.hz.length + ' lines';
  document.getElementById('low-coherence').textContent = f.low_coherence_below;
  const c = scope.charts;
  const measured = (label, values, colour) => ({
    label, type: 'scatter', showLine: false, pointRadius: 4, borderColor: colour, backgroundColor: colour,
    pointBackgroundColor: f.hz.map((_, i) => (f.low_coherence[i] ? '#fff' : colour)),
    pointBorderColor: f.hz.map((_, i) => (f.low_coherence[i] ? '#999' : colour)),
    data: f.hz.map((hz, i) => ({ x: hz, y: values[i] })).filter((p) => p.y !== null),
  });
  const predicted = (label, hz, values, colour) => ({
    label, borderColor: colour, backgroundColor: colour, borderDash: [6, 3], pointRadius: 0,
    spanGaps: false, data: hz.map((x, i) => ({ x, y: values[i] === null ? NaN : values[i] })),
  });
  const p = f.prediction;
  document.getElementById('predicted-margins').textContent = predictedMargins(p);
  for (const [name, key] of [['magnitude', 'magnitude_db'], ['phase', 'phase_deg']]) {
    const sets = [];
    for (const fn of ['s', 't', 'l']) {
      sets.push(measured(fn.toUpperCase() + ' measured', f.functions[fn][key], colours[fn]));
      if (p) sets.push(predicted(fn.toUpperCase() + ' predicted', p.hz, p.functions[fn][key], colours[fn]));
    }
    c[name].data.datasets = sets;
    c[name].update('none');
  }
  c.coherence.data.datasets = [measured('coherence', f.coherence, '#444')];
  c.coherence.options.scales.y.min = 0;
  c.coherence.options.scales.y.max = 1;
  // The three panels share one frequency axis: the prediction's span, else the lines'.
  const span = p ? [p.hz[0], p.hz[p.hz.length - 1]] : f.hz.length ? [f.hz[0] / 1.5, f.hz[f.hz.length - 1] * 1.5] : [1, 1e4];
  for (const name of ['magnitude', 'phase', 'coherence']) {
    c[name].options.scales.x.min = span[0];
    c[name].options.scales.x.max = span[1];
    c[name].update('none');
  }
  const ny = [{ label: '-1', data: [{ x: -1, y: 0 }], pointStyle: 'crossRot', pointRadius: 8, borderColor: '#000' }];
  ny.push(Object.assign(measured('L measured', f.functions.l.re, colours.l), {
    data: f.hz.map((_, i) => ({ x: f.functions.l.re[i], y: f.functions.l.im[i] })).filter((q) => q.x !== null),
  }));
  if (p) {
    ny.push({
      label: 'L predicted', showLine: true, borderDash: [6, 3], pointRadius: 0, borderColor: colours.l,
      data: p.hz.map((_, i) => ({ x: p.functions.l.re[i], y: p.functions.l.im[i] })).filter((q) => q.x !== null),
    });
  }
  c.nyquist.data.datasets = ny;
  c.nyquist.update('none');
}

// "Predicted (loop as run, ...): phase margin 44.6 deg at 50.0 Hz, gain margin 11.2 dB."
function predictedMargins(p) {
  const m = p && p.margins;
  if (!m || m.phase_margin_deg === null || m.phase_margin_deg === undefined) return '';
  const gm = m.gain_margin_db === null || m.gain_margin_db === undefined ? '' : ', gain margin ' + m.gain_margin_db.toFixed(1) + ' dB';
  return 'Predicted (' + m.form + '): phase margin ' + m.phase_margin_deg.toFixed(1) + ' deg at ' +
    m.crossover_hz.toFixed(1) + ' Hz' + gm + '.';
}

let fractionsShown = false;
function drawTune(t) {
  scope.last.tune = t;
  const form = document.getElementById('tune');
  if (!t.tuning) {
    form.querySelectorAll('input, button').forEach((e) => (e.disabled = true));
    document.getElementById('tune-result').textContent = 'No tuning: ' + t.why + '.';
    return;
  }
  document.getElementById('running-fractions').textContent = 'gamma ' + t.gamma + ', p ' + t.p;
  document.getElementById('running-reference').textContent = t.reference;
  if (!fractionsShown) {
    document.getElementById('gamma').value = t.gamma;
    document.getElementById('p').value = t.p;
    fractionsShown = true;
  }
  const body = document.querySelector('#tune-history tbody');
  body.replaceChildren();
  for (const r of t.requests) {
    const tr = document.createElement('tr');
    tr.dataset.configId = r.config_id;
    let answer = r.published ? 'sent' : 'refused: ' + r.reason;
    if (r.answer) answer = r.answer.accepted ? 'applied at ' + r.answer.applied_at_k : 'refused by the controller: ' + r.answer.reason;
    const change = r.reference ? 'reference ' + r.reference : 'gamma ' + r.gamma + ', p ' + r.p;
    [r.config_id, change, r.published ? r.apply_k : '-', answer].forEach((v) => tr.appendChild(cell(v)));
    body.appendChild(tr);
  }
  const pending = scope.pendingTune;
  if (pending) {
    const r = t.requests.find((q) => q.config_id === pending);
    if (r && r.answer) {
      const out = document.getElementById('tune-result');
      out.className = r.answer.accepted ? 'ok' : 'refused';
      out.textContent = r.answer.accepted
        ? 'Applied at sample ' + r.answer.applied_at_k + ' (' + (r.reference ? 'reference ' + r.reference : 'gamma ' + r.gamma + ', p ' + r.p) + ')'
        : 'Refused by the controller: ' + r.answer.reason;
      scope.pendingTune = null;
    }
  }
}

// Sends one change and shows what came of it: scheduled at a sample, or refused and why.
async function sendChange(body, what) {
  const out = document.getElementById('tune-result');
  out.className = '';
  out.textContent = 'Checking ' + what + '...';
  try {
    const r = await fetch('api/tune', {
      method: 'POST', headers: { 'Content-Type': 'application/json', 'X-Crest-Token': scopeToken }, body: JSON.stringify(body),
    });
    const j = await r.json();
    if (j.published) {
      out.className = 'ok';
      out.textContent = (j.reference ? 'Within the travel' : 'Certified in ' + j.certify_s.toFixed(2) + ' s') +
        '; scheduled at sample ' + j.apply_k;
      out.dataset.applyK = j.apply_k;
      scope.pendingTune = j.config_id;
    } else {
      out.className = 'refused';
      out.textContent = 'Refused, nothing sent: ' + (j.reason || j.error);
    }
  } catch (e) {
    out.className = 'refused';
    out.textContent = 'The scope did not answer: ' + e;
  }
}

document.getElementById('tune').addEventListener('submit', (ev) => {
  ev.preventDefault();
  const body = { gamma: Number(document.getElementById('gamma').value), p: Number(document.getElementById('p').value) };
  sendChange(body, 'gamma ' + body.gamma + ', p ' + body.p);
});

// The reference form shows the keys of the kind chosen, named as in the parameter file.
const refKind = document.getElementById('ref-kind');
function showReferenceKeys() {
  const kind = refKind.value;
  document.getElementById('ref-value-name').textContent = kind === 'constant' ? 'position_m' : 'amplitude_m';
  document.getElementById('ref-value').parentElement.style.display = kind === 'none' ? 'none' : '';
  document.getElementById('ref-at').style.display = kind === 'step' ? '' : 'none';
  document.getElementById('ref-frequency').style.display = kind === 'sine' ? '' : 'none';
}
refKind.addEventListener('change', showReferenceKeys);
showReferenceKeys();

document.getElementById('reference').addEventListener('submit', (ev) => {
  ev.preventDefault();
  const kind = refKind.value;
  const map = { kind: kind };
  // Number('') is 0: an empty field is sent as text, and the server names it.
  const number = (id) => { const v = document.getElementById(id).value; return v === '' ? v : Number(v); };
  if (kind === 'constant') map.position_m = number('ref-value');
  if (kind === 'step' || kind === 'sine') map.amplitude_m = number('ref-value');
  if (kind === 'step') map.at_s = number('ref-at-s');
  if (kind === 'sine') map.frequency_hz = number('ref-frequency-hz');
  sendChange({ reference: map }, 'reference ' + JSON.stringify(map));
});

async function loop() {
  let tick = 0;
  for (;;) {
    const started = performance.now();
    try {
      if (!info) {
        info = await get('api/info');
        document.getElementById('deployment').textContent =
          info.deploy + ' · ' + info.mode + ' · ' + info.sample_rate_hz + ' Hz' + (info.run ? ' · run ' + info.run : '');
      }
      // No more points than the chart has pixels across: the server decimates, the browser draws less.
      const last = Math.round(Number(windowSelect.value) * info.sample_rate_hz);
      const points = Math.max(100, Math.round(scope.charts.position.width));
      drawSignals(await get('api/signals?last=' + last + '&points=' + points));
      drawStatus(await get('api/status'));
      if (tick % 5 === 0) {
        // The frequency charts are drawn again only when a line or the prediction changed.
        const f = await get('api/frequency');
        const key = JSON.stringify([f.hz, f.coherence, f.prediction ? f.prediction.hz.length : 0]);
        if (key !== scope.frequencyKey) {
          drawFrequency(f);
          scope.frequencyKey = key;
        }
        drawTune(await get('api/tune'));
      }
      scope.updates++;
      scope.error = null;
    } catch (e) {
      scope.error = String(e);
      document.getElementById('deployment').textContent = 'the scope is not answering (' + e + ')';
    }
    tick++;
    const seconds = (performance.now() - scope.started) / 1000;
    document.getElementById('page-rate').textContent = (scope.updates / seconds).toFixed(1) + ' updates/s';
    await new Promise((r) => setTimeout(r, Math.max(0, 100 - (performance.now() - started))));
  }
}
loop();
