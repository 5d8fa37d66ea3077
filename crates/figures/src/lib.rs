//! swarmtwin's figures, drawn with plotters into PNG files with the embedded
//! font: [`plot`] holds line charts (training curves, replay time series) and
//! the drawing helpers; [`charts`] the box plots, grouped bars, coverage heat
//! maps and motion-layer traces of the experiments and the replay.

pub mod charts;
pub mod plot;

pub use charts::{
    BarGroup, BoxPanel, HeatMap, TracePanel, box_plots, five_numbers, grouped_bars, heat_maps,
    marks, traces,
};
pub use plot::{Series, line_chart, line_charts};
