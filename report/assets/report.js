// ttfit report: draws the figures embedded in #ttfit-figures with Plotly (inlined above), switches
// the test-against-model charts between frequency and order axes, and checks itself: when every
// chart is drawn, <body> gets data-ttfit-ready="1", data-ttfit-check (per figure: traces, data
// points, drawn SVG marks) and data-ttfit-errors (script errors, [] when none). Opened with
// "#svg" it also exports every figure as SVG (elements div.ttfit-svg with the figure's id and its
// SVG as a data URL), which `ttfit report` reads through a headless browser.
(function () {
  'use strict';
  var errors = window.ttfitErrors || [];
  var body = document.body;
  function finish(check) {
    body.setAttribute('data-ttfit-check', JSON.stringify(check));
    body.setAttribute('data-ttfit-errors', JSON.stringify(errors));
    body.setAttribute('data-ttfit-ready', '1');
  }
  var figures;
  try {
    figures = JSON.parse(document.getElementById('ttfit-figures').textContent);
  } catch (e) {
    errors.push('figures: ' + e.message);
    finish([]);
    return;
  }
  if (typeof Plotly === 'undefined') {
    errors.push('the charting library did not load');
    finish([]);
    return;
  }
  var config = {displaylogo: false, displayModeBar: 'hover', responsive: true, scrollZoom: false,
                modeBarButtonsToRemove: ['select2d', 'lasso2d', 'sendDataToCloud']};
  var views = {};  // id -> {hz: {data, layout}, order: {data, layout}}
  function count(data) {
    var n = 0;
    data.forEach(function (t) {
      if (t.type === 'heatmap') {
        (t.z || []).forEach(function (row) { row.forEach(function (v) { if (v !== null) n++; }); });
      } else {
        (t.y || []).forEach(function (v) { if (v !== null) n++; });
      }
    });
    return n;
  }
  var drawn = figures.map(function (f) {
    var el = document.getElementById('fig-' + f.id);
    views[f.id] = {hz: {data: f.data, layout: f.layout}, order: f.order || null};
    return Plotly.newPlot(el, f.data, f.layout, config).then(function () { return el; });
  });
  // frequency / order axis for every chart that has an order view ("#order" opens in orders)
  var buttons = document.querySelectorAll('button[data-axis]');
  function setAxis(axis) {
    Array.prototype.forEach.call(buttons, function (o) { o.classList.toggle('active', o.getAttribute('data-axis') === axis); });
    return Promise.all(figures.map(function (f) {
      var v = views[f.id];
      if (!v.order) return null;
      var view = axis === 'order' ? v.order : v.hz;
      var layout = Object.assign({}, view.layout, {height: f.layout.height, margin: f.layout.margin,
                                                   title: f.layout.title, hovermode: f.layout.hovermode,
                                                   paper_bgcolor: f.layout.paper_bgcolor, plot_bgcolor: f.layout.plot_bgcolor});
      return Plotly.react(document.getElementById('fig-' + f.id), view.data, layout, config);
    }));
  }
  Array.prototype.forEach.call(buttons, function (b) {
    b.addEventListener('click', function () { setAxis(b.getAttribute('data-axis')); });
  });
  Promise.all(drawn).then(function (els) {
    return (location.hash.indexOf('order') >= 0 && buttons.length ? setAxis('order') : Promise.resolve()).then(function () { return els; });
  }).then(function (els) {
    var check = els.map(function (el, i) {
      var f = figures[i];
      var marks = el.querySelectorAll('.scatterlayer .point, .scatterlayer .js-line, .heatmaplayer image, ' +
                                      '.barlayer .point, .hm image').length;
      var xaxis = el.layout && el.layout.xaxis && el.layout.xaxis.title ? el.layout.xaxis.title.text || '' : '';
      return {id: f.id, traces: (el.data || []).length, points: count(el.data || []), marks: marks, xaxis: xaxis};
    });
    if (location.hash.indexOf('svg') < 0) {
      finish(check);
      return;
    }
    var exports = els.map(function (el, i) {
      var w = el.offsetWidth || 900;
      return Plotly.toImage(el, {format: 'svg', width: w, height: figures[i].layout.height}).then(function (url) {
        var d = document.createElement('div');
        d.className = 'ttfit-svg';
        d.setAttribute('data-figure', figures[i].id);
        d.setAttribute('data-url', url);
        d.hidden = true;
        body.appendChild(d);
      });
    });
    return Promise.all(exports).then(function () { finish(check); });
  }).catch(function (e) {
    errors.push('drawing: ' + (e && e.message ? e.message : String(e)));
    finish([]);
  });
})();
