//! Timing effects: a channel group reported late.

use super::bad;
use super::{ApplyContext, ChannelGroup, Effect, Perturbations, Signal, finite};
use serde::{Deserialize, Serialize};
use sheave_model::Error;
use sheave_model::Robot;

/// `latency`: a channel group is reported late (sample-and-hold of older values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Latency {
    /// The delayed channel group.
    pub channel: ChannelGroup,
    /// Delay (s): the group reports at `t` what was true at `t - delay`. Negative
    /// values (a group early against the others) are accepted by the estimator only.
    pub delay: f64,
}

#[typetag::serde(name = "latency")]
impl Effect for Latency {
    fn signals(&self, robot: &Robot) -> Vec<Signal> {
        if self.delay > 0.0 {
            self.channel.channels(robot)
        } else {
            Vec::new()
        }
    }
    fn origin(&self) -> &'static str {
        "bus and filter delays: a sensor's value is reported some time after it was true"
    }
    fn apply(&self, _ctx: &ApplyContext<'_>, p: &mut Perturbations) -> Result<(), Error> {
        // Either sign: the estimator models a group that is early against the others
        // (the simulator, which cannot read the future, refuses a negative delay).
        finite(&[self.delay], "delay")?;
        if self.delay.abs() > 10.0 {
            return Err(bad(
                format!("`delay` = {} s is not a plausible latency", self.delay),
                "give a delay within +-10 s",
            ));
        }
        p.latency.push((self.channel, self.delay));
        Ok(())
    }
}
