// The linked plots below the 3D view (uPlot): CoM x / y / z, normal forces, base tilt, update
// time. Their cursors are synchronized, a vertical line follows the replay time, and a click
// seeks the replay there.
import uPlot from 'uplot';
import { column } from './log.js';

const COM = [
  ['actual', '#d62728', 1.5, []],
  ['desired', '#ff9f1c', 1.2, [6, 3]],
  ['planned', '#6a3d9a', 1.2, []],
  ['reference', '#7f7f7f', 1, [2, 3]],
];
const LIMB_COLOURS = ['#1f77b4', '#2ca02c', '#e377c2', '#8c564b'];

// The plots' definitions: title, unit, series [label, colour, width, dash, values].
export function plotDefinitions(replay) {
  const f = replay.frames;
  const com = (k) => COM.map(([label, colour, width, dash], s) => [label, colour, width, dash,
    column(f, ['com_true', 'com_desired', 'com_planned', 'com_ref'][s], 3, k)]);
  const forces = [];
  replay.limbs.forEach((limb, l) => {
    forces.push([`${limb} measured`, LIMB_COLOURS[l], 1.4, [], column(f, 'normal_measured', 4, l)]);
    forces.push([`${limb} desired`, LIMB_COLOURS[l], 1, [5, 3], column(f, 'normal_desired', 4, l)]);
  });
  return [
    { id: 'com_x', title: 'CoM x', unit: 'm', series: com(0) },
    { id: 'com_y', title: 'CoM y', unit: 'm', series: com(1) },
    { id: 'com_z', title: 'CoM z', unit: 'm', series: com(2) },
    { id: 'normal_force', title: 'Normal force (limb frame z)', unit: 'N', series: forces },
    { id: 'tilt', title: 'Base tilt', unit: 'deg', series: [['tilt', '#17becf', 1.4, [], f.tilt_deg]] },
    {
      id: 'update_time', title: 'update() time (max per frame)', unit: 'us',
      series: [
        ['total', '#333333', 1.4, [], f.update_total],
        ['IK', '#1f77b4', 1, [], f.update_ik],
        ['controller', '#ff7f0e', 1, [], f.update_controller],
      ],
    },
  ];
}

export class Plots {
  constructor(parent, replay, onSeek) {
    this.replay = replay;
    this.charts = [];
    this.lines = [];
    const defs = plotDefinitions(replay);
    const t = replay.frames.t;
    for (const d of defs) {
      const box = document.createElement('div');
      box.className = 'plot';
      box.dataset.plot = d.id;
      parent.appendChild(box);
      const opts = {
        title: `${d.title} [${d.unit}]`,
        width: 400,
        height: 180,
        cursor: { sync: { key: 'mcpc' }, drag: { x: false, y: false } },
        legend: { show: true, live: false },
        scales: { x: { time: false } },
        axes: [{ size: 28 }, { size: 62 }],
        series: [{ label: 't [s]' }, ...d.series.map(([label, stroke, width, dash]) => ({ label, stroke, width, dash, spanGaps: false }))],
      };
      const chart = new uPlot(opts, [t, ...d.series.map((s) => s[4])], box);
      const line = document.createElement('div');
      line.className = 'plot-time';
      chart.over.appendChild(line);
      chart.over.addEventListener('click', () => {
        if (chart.cursor.left >= 0) onSeek(chart.posToVal(chart.cursor.left, 'x'));
      });
      this.charts.push({ id: d.id, chart, box });
      this.lines.push(line);
    }
  }

  resize(width) {
    for (const { chart } of this.charts) chart.setSize({ width, height: 180 });
  }

  // Moves the time line of every plot to t (no redraw of the curves).
  setTime(t) {
    this.charts.forEach(({ chart }, k) => {
      const x = chart.valToPos(t, 'x');
      this.lines[k].style.transform = `translateX(${x}px)`;
    });
  }

  // Points per series of each plot (for the browser test).
  counts() {
    return this.charts.map(({ id, chart }) => ({ id, series: chart.series.length - 1, points: chart.data[0].length, lengths: chart.data.map((s) => s.length) }));
  }
}
