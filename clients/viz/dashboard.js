// coevo dashboard: the pages' script. Each page is a shell (server.cc) whose <body data-page>
// names what this script renders from the JSON API (docs/VIEWING.md). Charts are uPlot's; the
// studies' Markdown is rendered by marked. window.coevoDashboard tells tests what a page shows.
'use strict';

(function () {
  const main = document.getElementById('main');
  const params = new URLSearchParams(location.search);
  const state = { page: document.body.dataset.page, points: 0, generation: null, error: null, ready: false };
  window.coevoDashboard = state;

  // ---- Helpers --------------------------------------------------------------------------------
  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (v === undefined || v === null || v === false) continue;
      if (k === 'class') e.className = v;
      else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v === true ? '' : v);
    }
    for (const c of children.flat()) {
      if (c === undefined || c === null) continue;
      e.append(c instanceof Node ? c : document.createTextNode(String(c)));
    }
    return e;
  }
  async function api(path, options) {
    let r;
    try {
      r = await fetch(path, options);
    } catch (e) {
      throw new Error('the dashboard cannot be reached (' + e.message + ')');
    }
    let body = null;
    try { body = await r.json(); } catch (e) { /* not JSON */ }
    if (!r.ok) throw new Error((body && body.error) || `${r.status} ${r.statusText}`);
    return body;
  }
  function showError(message, where) {
    state.error = message;
    const box = el('div', { class: 'error', role: 'alert' }, message);
    (where || main).prepend(box);
    return box;
  }
  const num = (x, digits = 2) => (x === undefined || x === null || Number.isNaN(Number(x))) ? '–' : Number(x).toFixed(digits);
  function duration(s) {
    if (s === undefined || s === null) return '–';
    s = Math.round(s);
    if (s < 120) return s + ' s';
    if (s < 7200) return Math.round(s / 60) + ' min';
    if (s < 172800) return (s / 3600).toFixed(1) + ' h';
    return (s / 86400).toFixed(1) + ' d';
  }
  const when = s => s ? new Date(s * 1000).toLocaleString() : '–';
  const link = (href, text) => el('a', { href }, text);
  const experimentHref = id => '/experiment?id=' + encodeURIComponent(id);
  const palette = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf', '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22'];
  function alpha(hex, a) {
    const n = parseInt(hex.slice(1), 16);
    return `rgba(${n >> 16},${(n >> 8) & 255},${n & 255},${a})`;
  }
  // Best so far is a step: it holds until the next improvement.
  const stepped = () => uPlot.paths.stepped({ align: 1 });
  function chartWidth(container) { return Math.max(320, Math.min(container.clientWidth || 900, 1100)); }

  // ---- The experiments page --------------------------------------------------------------------
  const COLUMNS = [
    ['id', 'Id'], ['name', 'Name'], ['owner', 'Owner'], ['robot', 'Robot'], ['mode', 'Mode'],
    ['controller_optimizer', 'Optimizer'], ['engine', 'Engine'], ['state', 'State'], ['generation', 'Generation'],
    ['evaluations', 'Evaluations'], ['evaluations_per_s', 'Eval/s'], ['best_distance_cm', 'Best cm'],
    ['kept_fraction', 'Kept at check'], ['peak_contact_impulse', 'Peak impact'], ['started_unix_s', 'Started'],
    ['time_left_s', 'Time left'],
  ];
  function cell(row, key) {
    const v = row[key];
    switch (key) {
      case 'id': return link(experimentHref(row.id), row.id);
      case 'generation': return `${row.generation} of ${row.generations}`;
      case 'evaluations': return row.evaluation_budget ? `${row.evaluations} of ${row.evaluation_budget}` : String(row.evaluations);
      case 'evaluations_per_s': return num(v, 1);
      case 'best_distance_cm': return num(v, 2);
      case 'kept_fraction': return v === undefined ? '–' : (100 * v).toFixed(0) + ' %';
      case 'peak_contact_impulse': return num(v, 2);
      case 'started_unix_s': return when(v);
      case 'time_left_s': return duration(v);
      case 'state': return el('span', { class: 'state state-' + v, title: row.status_message || '' }, v);
      default: return v === undefined ? '' : String(v);
    }
  }

  function experimentsPage() {
    const query = { filter: params.get('filter') || '', sort: params.get('sort') || '', desc: params.get('desc') === '1',
                    offset: Number(params.get('offset') || 0), limit: 50 };
    const selected = new Set();
    const filter = el('input', { type: 'search', placeholder: 'Filter: words of the id, name, robot, mode, optimizer, state…',
                                 value: query.filter, class: 'filter', 'aria-label': 'Filter' });
    const compare = el('button', { type: 'button', disabled: true, onclick: () => {
      location.href = '/compare?ids=' + [...selected].map(encodeURIComponent).join(',');
    } }, 'Compare selected');
    const summary = el('span', { class: 'summary' });
    const errors = el('div');
    const table = el('table', { class: 'experiments' });
    const pager = el('div', { class: 'pager' });
    main.replaceChildren(el('h1', {}, 'Experiments'), el('div', { class: 'toolbar' }, filter, compare, summary), errors, table, pager);
    let timer = null, inflight = false;
    filter.addEventListener('input', () => { query.filter = filter.value; query.offset = 0; refresh(); });

    function header() {
      const tr = el('tr', {}, el('th', {}, ''));
      for (const [key, label] of COLUMNS) {
        const arrow = query.sort === key ? (query.desc ? ' ▼' : ' ▲') : '';
        tr.append(el('th', { class: 'sortable', 'data-key': key, onclick: () => {
          if (query.sort === key) query.desc = !query.desc; else { query.sort = key; query.desc = false; }
          refresh();
        } }, label + arrow));
      }
      return el('thead', {}, tr);
    }
    async function refresh() {
      if (inflight) return;
      inflight = true;
      clearTimeout(timer);
      const qs = new URLSearchParams({ filter: query.filter, sort: query.sort, desc: query.desc ? '1' : '0',
                                       offset: query.offset, limit: query.limit });
      history.replaceState(null, '', '/?' + qs.toString());
      try {
        const list = await api('/api/experiments?' + qs.toString());
        errors.replaceChildren(...(list.errors || []).map(m => el('div', { class: 'error', role: 'alert' }, m)));
        state.error = (list.errors || [])[0] || null;
        const body = el('tbody');
        for (const row of list.rows || []) {
          const box = el('input', { type: 'checkbox', 'aria-label': 'select ' + row.id, checked: selected.has(row.id), onchange: e => {
            if (e.target.checked) selected.add(row.id); else selected.delete(row.id);
            compare.disabled = selected.size < 1;
          } });
          body.append(el('tr', { 'data-id': row.id }, el('td', {}, box), COLUMNS.map(([k]) => el('td', { class: 'c-' + k }, cell(row, k)))));
        }
        table.replaceChildren(header(), body);
        summary.textContent = `${list.matched} of ${list.total} experiments`;
        const pages = Math.max(1, Math.ceil(list.matched / query.limit));
        const current = Math.floor(query.offset / query.limit) + 1;
        pager.replaceChildren(
          el('button', { type: 'button', disabled: current <= 1, onclick: () => { query.offset -= query.limit; refresh(); } }, '‹ Previous'),
          ` page ${current} of ${pages} `,
          el('button', { type: 'button', disabled: current >= pages, onclick: () => { query.offset += query.limit; refresh(); } }, 'Next ›'));
        state.rows = (list.rows || []).length;
        state.total = list.total;
        state.ready = true;
      } catch (e) {
        errors.replaceChildren(el('div', { class: 'error', role: 'alert' }, e.message));
        state.error = e.message;
      } finally {
        inflight = false;
        timer = setTimeout(refresh, 1000);
      }
    }
    refresh();
  }

  // ---- Charts ----------------------------------------------------------------------------------
  // Per-generation curves of both populations: best, mean with a band of one standard deviation,
  // and the best so far.
  // `previous`: the chart drawn before, given new data in place when it shows the same populations
  // (a live page redraws at every generation; re-creating the chart would rebuild its DOM).
  function fitnessChart(container, series, previous) {
    const gens = [...new Set(series.flatMap(s => s.generation))].sort((a, b) => a - b);
    const index = new Map(gens.map((g, i) => [g, i]));
    const data = [gens];
    const lines = [{ label: 'generation' }];
    const bands = [];
    series.forEach((s, k) => {
      const color = palette[k % palette.length];
      const col = () => new Array(gens.length).fill(null);
      const best = col(), mean = col(), lo = col(), hi = col(), sofar = col();
      s.generation.forEach((g, i) => {
        const j = index.get(g);
        best[j] = s.best[i]; mean[j] = s.mean[i]; sofar[j] = s.best_so_far[i];
        lo[j] = s.mean[i] - s.stddev[i]; hi[j] = s.mean[i] + s.stddev[i];
      });
      const base = data.length;
      data.push(hi, lo, mean, best, sofar);
      lines.push({ label: s.population + ' mean+sd', stroke: alpha(color, 0.25), width: 0.5, points: { show: false } },
                 { label: s.population + ' mean−sd', stroke: alpha(color, 0.25), width: 0.5, points: { show: false } },
                 { label: s.population + ' mean', stroke: color, dash: [4, 4], width: 1 },
                 { label: s.population + ' best', stroke: color, width: 1.5 },
                 { label: s.population + ' best so far', stroke: color, width: 2.5, paths: stepped() });
      bands.push({ series: [base, base + 1], fill: alpha(color, 0.12) });
    });
    if (previous && previous.series.length === lines.length) {
      previous.setData(data);
      return previous;
    }
    const opts = {
      width: chartWidth(container), height: 320, series: lines, bands,
      scales: { x: { time: false } },
      axes: [{ label: 'generation' }, { label: 'distance (cm)' }],
    };
    if (previous) previous.destroy();
    container.replaceChildren();
    return new uPlot(opts, data, container);
  }

  function rateChart(container, rates) {
    const xs = rates.map(r => r.unix_s), ys = rates.map(r => r.evaluations_per_s);
    const opts = { width: chartWidth(container), height: 200,
                   series: [{ label: 'time' }, { label: 'evaluations per second', stroke: '#2ca02c', width: 1.5 }],
                   axes: [{}, { label: 'evaluations / s' }] };
    container.replaceChildren();
    if (xs.length < 2) {
      container.append(el('p', { class: 'note' }, 'Not measured yet: the dashboard measures the rate while it watches a running experiment.'));
      return null;
    }
    return new uPlot(opts, [xs, ys], container);
  }

  // Merges the columns of a later history page into `into`.
  function mergeSeries(into, page) {
    for (const s of page.series || []) {
      let t = into.find(x => x.population === s.population);
      if (!t) { into.push(s); continue; }
      for (const k of ['generation', 'evaluations', 'best', 'mean', 'stddev', 'best_so_far', 'failed']) for (const v of s[k]) t[k].push(v);
    }
  }
  const countPoints = series => series.reduce((n, s) => n + s.generation.length, 0);

  // ---- One experiment --------------------------------------------------------------------------
  async function experimentPage() {
    const id = params.get('id');
    if (!id) { showError('No experiment id: open one from the experiments page.'); return; }
    let detail;
    try {
      detail = await api('/api/experiment?id=' + encodeURIComponent(id));
    } catch (e) {
      main.replaceChildren(el('h1', {}, id));
      showError(e.message);
      state.ready = true;
      return;
    }
    const enc = encodeURIComponent(id);
    const facts = el('dl', { class: 'facts' });
    const chart = el('div', { class: 'chart', id: 'fitness-chart' });
    const rate = el('div', { class: 'chart', id: 'rate-chart' });
    const awaiting = el('div', { class: 'awaiting' });
    const replayBox = el('div', { class: 'replay' });
    const controls = el('div', { class: 'controls' });
    const live = el('span', { class: 'live' }, '');
    main.replaceChildren(
      el('h1', {}, detail.row.name || id, ' ', live),
      el('p', { class: 'subtitle' }, id),
      facts, controls, awaiting,
      el('h2', {}, 'Fitness per generation'), chart,
      el('h2', {}, 'Evaluations per second'), rate,
      el('h2', {}, 'Best pair in 3D'), replayBox,
      el('h2', {}, 'Downloads'),
      el('p', {}, link('/download/history.csv?id=' + enc, 'history.csv'), ' · ', link('/download/best.json?id=' + enc, 'best.json'),
         ' · ', link('/download/spec.json?id=' + enc, 'spec.json')),
      el('h2', {}, 'Spec'), el('pre', { class: 'spec' }, JSON.stringify(detail.spec, null, 2)));

    function showFacts(row) {
      state.generation = row.generation;
      state.experimentState = row.state;
      const rows = [
        ['State', el('span', { class: 'state state-' + row.state, title: row.status_message || '' }, row.state)],
        ['Robot', row.robot], ['Mode', row.mode], ['Optimizer', row.controller_optimizer], ['Engine', row.engine],
        ['Owner', row.owner || '–'],
        ['Generation', el('span', { id: 'generation' }, `${row.generation} of ${row.generations}`)],
        ['Evaluations', row.evaluation_budget ? `${row.evaluations} of ${row.evaluation_budget}` : String(row.evaluations)],
        ['Evaluations per second', num(row.evaluations_per_s, 1)],
        ['Best distance', num(row.best_distance_cm, 2) + ' cm'],
        ['Kept at the check physics', row.kept_fraction === undefined ? '–' : (100 * row.kept_fraction).toFixed(1) + ' %'],
        ['Peak contact impulse', num(row.peak_contact_impulse, 3) + ' kg·cm/s'],
        ['Started', when(row.started_unix_s)], ['Time left', duration(row.time_left_s)],
      ];
      if (row.status_message) rows.push(['Status', row.status_message]);
      facts.replaceChildren(...rows.flatMap(([k, v]) => [el('dt', {}, k), el('dd', {}, v)]));
    }
    showFacts(detail.row);
    state.leases = (detail.leases || []).reduce((n, l) => n + l.pairs, 0);

    function showAwaiting(list, leases) {
      awaiting.replaceChildren();
      if (leases && leases.length) {
        awaiting.append(el('h2', {}, 'Pairs under lease'),
          el('table', { class: 'leases' }, el('tr', {}, el('th', {}, 'worker (client key)'), el('th', {}, 'pairs')),
             leases.map(l => el('tr', {}, el('td', {}, l.server ? 'the server (a Run)' : l.client_key || '(no key)'), el('td', {}, String(l.pairs))))));
      }
      if (!list || !list.length) return;
      awaiting.append(el('h2', {}, 'Awaiting proposals'),
        el('ul', {}, list.map(a => el('li', {}, `${a.population}: generation ${a.generation}, ${a.missing} of ${a.count} genomes missing` +
                                                  (a.genome_length ? ` (${a.genome_length} weights each)` : '')))));
    }
    showAwaiting(detail.awaiting_proposals, detail.leases);

    if (detail.allow_control) {
      const act = async (what) => {
        if (!confirm(`${what} experiment ${id}?`)) return;
        try {
          await api(`/api/${what}?id=${enc}`, { method: 'POST', headers: { 'X-Coevo-Dashboard': '1' } });
          if (what === 'delete') location.href = '/'; else location.reload();
        } catch (e) { showError(e.message, controls); }
      };
      controls.append(el('button', { type: 'button', onclick: () => act('cancel') }, 'Cancel'), ' ',
                      el('button', { type: 'button', class: 'danger', onclick: () => act('delete') }, 'Delete'));
    }

    let bestShown = null;
    function showReplay(best) {
      if (!best || !best.pair) {
        replayBox.replaceChildren(el('p', { class: 'note' }, 'No successful evaluation yet.'));
        return;
      }
      if (bestShown === best.id) return;
      bestShown = best.id;
      const frame = el('iframe', { src: '/replay?id=' + enc + '&best=' + best.id, title: 'best pair in 3D', class: 'replay-frame' });
      replayBox.replaceChildren(el('p', {}, `Pair ${best.id} of generation ${best.generation}: ${num(best.evaluation.distance_cm, 2)} cm` +
                                            (best.kept_fraction !== undefined ? `, keeps ${(100 * best.kept_fraction).toFixed(1)} % at the check physics` : '')),
                                frame);
    }
    showReplay(detail.best);
    rateChart(rate, detail.rates || []);

    // History: everything so far once, then only the rows after the cursor, as they come.
    const series = [];
    let plot = null;
    function draw() {
      state.points = countPoints(series);
      if (!series.length) { chart.replaceChildren(el('p', { class: 'note' }, 'No generation has ended yet.')); return; }
      plot = fitnessChart(chart, series, plot);
    }
    let cursor = 0;
    try {
      const first = await api(`/api/history?id=${enc}&after=0`);
      mergeSeries(series, first);
      cursor = first.next;
      if (first.experiment && first.experiment.state) showFacts(first.experiment);
      draw();
      if (first.done) { live.textContent = ''; state.ready = true; return; }
    } catch (e) {
      showError(e.message);
    }
    state.ready = true;
    let detailTimer = null;
    const refreshDetail = async () => {
      try {
        const d = await api('/api/experiment?id=' + enc);
        showAwaiting(d.awaiting_proposals, d.leases);
        showReplay(d.best);
        rateChart(rate, d.rates || []);
      } catch (e) { /* the event stream reports errors */ }
    };
    live.textContent = '● live';
    const detailEvery = setInterval(refreshDetail, 5000);  // leases and proposals change within a generation
    const events = new EventSource(`/api/events?id=${enc}&after=${cursor}`);
    events.addEventListener('history', ev => {
      const page = JSON.parse(ev.data);
      if (page.after !== cursor) return;  // a reconnection's replay of rows already shown
      cursor = page.next;
      if ((page.series || []).length) {
        mergeSeries(series, page);
        draw();
        clearTimeout(detailTimer);
        detailTimer = setTimeout(refreshDetail, 300);
      }
      if (page.experiment && page.experiment.state) showFacts(page.experiment);
      state.lastEvent = Date.now();
      if (page.done) {
        clearInterval(detailEvery);
        events.close();
        live.textContent = '';
        refreshDetail();
      }
    });
    events.addEventListener('error', ev => {
      if (ev.data) {
        events.close();
        live.textContent = '';
        showError(JSON.parse(ev.data).error);
      } else {
        live.textContent = '○ reconnecting';
      }
    });
    events.addEventListener('open', () => { live.textContent = '● live'; });
  }

  // ---- Compare ---------------------------------------------------------------------------------
  // Best so far (over both populations) at each evaluation count of a history.
  function bestSoFarCurve(page) {
    const points = new Map();
    for (const s of page.series || []) {
      s.evaluations.forEach((e, i) => points.set(e, Math.max(points.get(e) || 0, s.best_so_far[i])));
    }
    const xs = [...points.keys()].sort((a, b) => a - b);
    let best = 0;
    return { xs, ys: xs.map(x => (best = Math.max(best, points.get(x)))) };
  }
  // The value of a step curve at x (its last point at or before x); null before its first.
  function at(curve, x) {
    let lo = 0, hi = curve.xs.length - 1, found = -1;
    while (lo <= hi) { const mid = (lo + hi) >> 1; if (curve.xs[mid] <= x) { found = mid; lo = mid + 1; } else hi = mid - 1; }
    return found < 0 ? null : curve.ys[found];
  }
  function quantile(sorted, q) {
    const pos = (sorted.length - 1) * q, i = Math.floor(pos), f = pos - i;
    return i + 1 < sorted.length ? sorted[i] + f * (sorted[i + 1] - sorted[i]) : sorted[i];
  }

  async function comparePage() {
    const ids = (params.get('ids') || '').split(',').filter(Boolean);
    const grouped = params.get('group') === '1';
    if (!ids.length) return comparePicker();
    const chart = el('div', { class: 'chart', id: 'compare-chart' });
    const toggle = el('label', {}, el('input', { type: 'checkbox', checked: grouped, onchange: e => {
      params.set('group', e.target.checked ? '1' : '0');
      location.search = params.toString();
    } }), ' Group seeds: the median and interquartile band of runs that differ only by seed');
    const legend = el('ul', { class: 'legend' });
    main.replaceChildren(el('h1', {}, 'Compare'), el('p', {}, toggle), chart, legend,
                         el('p', {}, link('/compare', 'Choose other experiments')));
    const runs = [];
    for (const id of ids) {
      try {
        const page = await api(`/api/history?id=${encodeURIComponent(id)}&after=0`);
        runs.push({ id, row: page.experiment, curve: bestSoFarCurve(page) });
      } catch (e) {
        showError(`${id}: ${e.message}`);
      }
    }
    state.runs = runs.length;
    const xs = [...new Set(runs.flatMap(r => r.curve.xs))].sort((a, b) => a - b);
    const data = [xs], lines = [{ label: 'evaluations' }], bands = [];
    if (grouped) {
      const groups = new Map();
      for (const r of runs) {
        const key = r.row.group || r.id;
        if (!groups.has(key)) groups.set(key, { label: r.row.group_label || r.id, runs: [] });
        groups.get(key).runs.push(r);
      }
      let k = 0;
      for (const g of groups.values()) {
        const color = palette[k++ % palette.length];
        const q1 = [], med = [], q3 = [];
        for (const x of xs) {
          const v = g.runs.map(r => at(r.curve, x)).filter(y => y !== null).sort((a, b) => a - b);
          q1.push(v.length ? quantile(v, 0.25) : null);
          med.push(v.length ? quantile(v, 0.5) : null);
          q3.push(v.length ? quantile(v, 0.75) : null);
        }
        const base = data.length;
        data.push(q3, q1, med);
        lines.push({ label: g.label + ' q3', stroke: alpha(color, 0.3), width: 0.5, points: { show: false }, paths: stepped() },
                   { label: g.label + ' q1', stroke: alpha(color, 0.3), width: 0.5, points: { show: false }, paths: stepped() },
                   { label: `${g.label} median (${g.runs.length} runs)`, stroke: color, width: 2, paths: stepped() });
        bands.push({ series: [base, base + 1], fill: alpha(color, 0.15) });
        legend.append(el('li', {}, el('span', { class: 'swatch', style: 'background:' + color }), `${g.label}: ${g.runs.length} runs`));
      }
      state.groups = groups.size;
    } else {
      runs.forEach((r, k) => {
        const color = palette[k % palette.length];
        data.push(xs.map(x => at(r.curve, x)));
        lines.push({ label: (r.row.name || r.id), stroke: color, width: 1.5, paths: stepped() });
        legend.append(el('li', {}, el('span', { class: 'swatch', style: 'background:' + color }),
                          link(experimentHref(r.id), r.row.name || r.id), ` ${r.row.group_label || ''}, seed ${r.row.seed || ''}`));
      });
    }
    state.series = data.length - 1;
    if (xs.length) {
      new uPlot({ width: chartWidth(chart), height: 380, series: lines, bands, scales: { x: { time: false } },
                  axes: [{ label: 'evaluations' }, { label: 'best distance so far (cm)' }] }, data, chart);
    } else {
      chart.append(el('p', { class: 'note' }, 'None of these has a generation yet.'));
    }
    state.ready = true;
  }

  async function comparePicker() {
    const form = el('div');
    main.replaceChildren(el('h1', {}, 'Compare'), el('p', {}, 'Choose experiments or run directories to overlay over evaluations.'), form);
    try {
      const list = await api('/api/experiments?limit=1000');
      for (const m of list.errors || []) showError(m);
      const boxes = (list.rows || []).map(row => el('label', { class: 'pick' },
        el('input', { type: 'checkbox', value: row.id }), ` ${row.name || row.id} · ${row.group_label} · seed ${row.seed} · ${row.state}`));
      const go = el('button', { type: 'button', onclick: () => {
        const ids = boxes.map(b => b.querySelector('input')).filter(i => i.checked).map(i => encodeURIComponent(i.value));
        if (ids.length) location.href = '/compare?ids=' + ids.join(',') + '&group=1';
      } }, 'Compare');
      form.append(...boxes, el('p', {}, go));
    } catch (e) { showError(e.message); }
    state.ready = true;
  }

  // ---- Studies ---------------------------------------------------------------------------------
  async function studiesPage() {
    main.replaceChildren(el('h1', {}, 'Studies'));
    try {
      const list = await api('/api/studies');
      const dirs = list.dirs || [];
      main.append(dirs.length ? el('ul', {}, dirs.map(d => el('li', {}, link('/study?dir=' + encodeURIComponent(d), d))))
                              : el('p', { class: 'note' }, 'No study directory (paper.md or compare.md) under --runs.'));
      state.studies = dirs.length;
    } catch (e) { showError(e.message); }
    state.ready = true;
  }

  async function studyPage() {
    const dir = params.get('dir') || '';
    main.replaceChildren(el('h1', {}, dir));
    try {
      const study = await api('/api/study?dir=' + encodeURIComponent(dir));
      const body = el('article', { class: 'study' });
      body.innerHTML = marked.parse(study.markdown || '');
      // The Markdown names its figures by file name: they are served by the dashboard.
      const imageUrl = name => `/api/study/image?dir=${encodeURIComponent(dir)}&name=${encodeURIComponent(name)}`;
      for (const img of body.querySelectorAll('img')) {
        const name = (img.getAttribute('src') || '').split('/').pop();
        if ((study.images || []).includes(name)) img.src = imageUrl(name);
      }
      // Figures the Markdown does not show itself.
      const shown = new Set([...body.querySelectorAll('img')].map(img => (img.getAttribute('src') || '').split('name=').pop()).map(decodeURIComponent));
      const figures = el('div', { class: 'figures' }, (study.images || []).filter(n => !shown.has(n)).map(n => el('figure', {}, el('img', { src: imageUrl(n), alt: n }), el('figcaption', {}, n))));
      const runs = (study.runs || []).map(id => link(experimentHref(id), id.replace(/^run:/, '')));
      const ids = (study.runs || []).map(encodeURIComponent).join(',');
      main.append(el('p', {}, link('/compare?group=1&ids=' + ids, `Compare its ${runs.length} runs`)),
                  figures.childElementCount ? el('h2', {}, 'Figures') : '', figures, body,
                  el('h2', {}, 'Runs'), el('p', { class: 'runs' }, runs.flatMap((a, i) => i ? [' · ', a] : [a])));
      state.images = (study.images || []).length;
      state.tables = body.querySelectorAll('table').length;
    } catch (e) { showError(e.message); }
    state.ready = true;
  }

  const pages = { experiments: experimentsPage, experiment: experimentPage, compare: comparePage, studies: studiesPage, study: studyPage };
  (pages[state.page] || experimentsPage)();
})();
