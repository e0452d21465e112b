//! [`Pipeline`]: the registered plugins, run stage by stage.

use crate::{Access, Plugin, Stage, StepContext};
use sph_core::{FieldError, Particles};
use sph_kernels::prelude::*;
use std::time::{Duration, Instant};

/// The plugins of a simulation in registration order, run stage by stage
/// ([`Stage::ALL`]). Built from the scene: only the plugins the scene names are present, and
/// only the fields they declare are allocated.
pub struct Pipeline<V: SphVector, K: Kernel> {
    plugins: Vec<Box<dyn Plugin<V, K>>>,
    timings: Vec<Duration>,
}

impl<V: SphVector, K: Kernel> Default for Pipeline<V, K> {
    fn default() -> Self {
        Self { plugins: Vec::new(), timings: Vec::new() }
    }
}

impl<V: SphVector, K: Kernel> Pipeline<V, K> {
    /// An empty pipeline.
    pub fn new() -> Self {
        Self::default()
    }
    /// Appends a plugin.
    pub fn push(&mut self, plugin: Box<dyn Plugin<V, K>>) {
        self.plugins.push(plugin);
        self.timings.push(Duration::ZERO);
    }
    /// The plugins' names in registration order.
    pub fn names(&self) -> Vec<&'static str> {
        self.plugins.iter().map(|p| p.name()).collect()
    }
    /// Whether a plugin of that name is registered.
    pub fn has(&self, name: &str) -> bool {
        self.plugins.iter().any(|p| p.name() == name)
    }
    /// Registers every field the plugins write (scalars default 0, vectors 0), then lets each
    /// plugin look up its handles. Fails if a plugin reads a field nobody writes.
    pub fn init(&mut self, particles: &mut Particles<V>) -> Result<(), FieldError> {
        for plugin in &self.plugins {
            for f in plugin.fields().into_iter().filter(|f| f.access == Access::Write) {
                if f.scalar {
                    particles.register_scalar(f.name, V::Real::zero())?;
                } else {
                    particles.register_vector(f.name, V::ZERO)?;
                }
            }
        }
        for plugin in &self.plugins {
            for f in plugin.fields().into_iter().filter(|f| f.access == Access::Read) {
                if f.scalar {
                    particles.scalar_handle(f.name)?;
                } else {
                    particles.vector_handle(f.name)?;
                }
            }
        }
        for plugin in &mut self.plugins {
            plugin.init(particles)?;
        }
        Ok(())
    }
    /// Runs every plugin of `stage`, in registration order.
    pub fn run_stage(&mut self, stage: Stage, ctx: &StepContext<'_, V, K>, particles: &mut Particles<V>) {
        for (plugin, t) in self.plugins.iter_mut().zip(&mut self.timings) {
            if plugin.stage() == stage {
                let _span = tracing::trace_span!("plugin", name = plugin.name()).entered();
                let start = Instant::now();
                plugin.run(ctx, particles);
                *t += start.elapsed();
            }
        }
    }
    /// Whether some plugin runs in `stage`.
    pub fn runs(&self, stage: Stage) -> bool {
        self.plugins.iter().any(|p| p.stage() == stage)
    }
    /// The most neighbour sweeps one plugin chains ([`Plugin::sweeps`]); 1 for an empty
    /// pipeline.
    pub fn max_sweeps(&self) -> usize {
        self.plugins.iter().map(|p| p.sweeps()).max().unwrap_or(1).max(1)
    }
    /// Wall time spent in each plugin so far, by name.
    pub fn timings(&self) -> Vec<(&'static str, Duration)> {
        self.plugins.iter().zip(&self.timings).map(|(p, t)| (p.name(), *t)).collect()
    }
}
