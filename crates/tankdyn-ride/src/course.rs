//! The road under each wheel from a course and a speed schedule.

use std::sync::Arc;

use tankdyn_terrain::{Course, SpeedSchedule};

use crate::{InputMemory, RideParams, WheelInput};

/// Wheel i runs on its side's profile at course position s_i(t) = start + s(t) + x_i, so a
/// rear wheel meets a bump (x_front − x_i)/v later than the front wheel (wheelbase filtering);
/// ż_i = dz/ds(s_i)·v(t).
///
/// Owns (shares) the course and the speed schedule, so a run that holds it is `Send + 'static`;
/// what it remembers between calls is a [`CourseMemory`].
#[derive(Debug, Clone)]
pub struct CourseInput {
    course: Arc<Course>,
    speed: Arc<SpeedSchedule>,
    /// Segment of the speed table found at the last evaluation (the search starts there).
    cursor: usize,
    start: f64,
    /// (x_i, runs on the left track).
    wheels: Vec<(f64, bool)>,
    /// (wheel index, x_i) of the wheels on the left and on the right track that have no
    /// partner at the same x on the other track.
    left_wheels: Vec<(usize, f64)>,
    right_wheels: Vec<(usize, f64)>,
    /// (left wheel, right wheel, x) of wheel pairs at the same x on tracks of the same grid:
    /// one grid look-up serves both.
    pairs: Vec<(usize, usize, f64)>,
    /// Smallest and largest x_i.
    x_range: (f64, f64),
    /// Course interval where both profiles are on their grids.
    inside: (f64, f64),
    /// (t [s], s(t) [m], v(t) [m/s]) of the last evaluation.
    last: (f64, f64, f64),
}

/// What a [`CourseInput`] remembers between calls: the speed-table segment and the last
/// evaluation. Part of a ride-model snapshot.
#[derive(Debug, Clone, Copy)]
pub struct CourseMemory {
    cursor: usize,
    last: (f64, f64, f64),
}

impl CourseInput {
    /// `start`: course position of the sprung-mass CG at t = 0 [m].
    pub fn new(
        course: Arc<Course>,
        speed: Arc<SpeedSchedule>,
        params: &RideParams,
        start: f64,
    ) -> Self {
        let split = Self::pair_up(&course, params);
        let inside = (
            course.left.s0().max(course.right.s0()),
            course.left.s_end().min(course.right.s_end()),
        );
        Self {
            course,
            speed,
            cursor: 0,
            start,
            wheels: params.wheels.iter().map(|w| (w.x, w.y >= 0.0)).collect(),
            left_wheels: split.0,
            right_wheels: split.1,
            pairs: split.2,
            x_range: params
                .wheels
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), w| {
                    (a.min(w.x), b.max(w.x))
                }),
            inside,
            last: (f64::NAN, 0.0, 0.0),
        }
    }

    fn pair_up(
        course: &Course,
        params: &RideParams,
    ) -> (
        Vec<(usize, f64)>,
        Vec<(usize, f64)>,
        Vec<(usize, usize, f64)>,
    ) {
        let mut left: Vec<(usize, f64)> = Vec::new();
        let mut right: Vec<(usize, f64)> = Vec::new();
        for (i, w) in params.wheels.iter().enumerate() {
            if w.y >= 0.0 {
                left.push((i, w.x));
            } else {
                right.push((i, w.x));
            }
        }
        let mut pairs = Vec::new();
        if course.left.same_grid(&course.right) {
            left.retain(|&(i, x)| match right.iter().position(|&(_, xr)| xr == x) {
                Some(k) => {
                    pairs.push((i, right.remove(k).0, x));
                    false
                }
                None => true,
            });
        }
        (left, right, pairs)
    }

    /// Default start: the rearmost wheel at s = 0.
    pub fn default_start(params: &RideParams) -> f64 {
        -params
            .wheels
            .iter()
            .map(|w| w.x)
            .fold(f64::INFINITY, f64::min)
    }

    /// Course position of the foremost wheel relative to the CG [m].
    pub fn front_offset(params: &RideParams) -> f64 {
        params
            .wheels
            .iter()
            .map(|w| w.x)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    pub fn course(&self) -> &Arc<Course> {
        &self.course
    }

    pub fn speed(&self) -> &Arc<SpeedSchedule> {
        &self.speed
    }

    /// Course position of the sprung-mass CG at t = 0 [m].
    pub fn start(&self) -> f64 {
        self.start
    }
}

impl InputMemory for CourseInput {
    type Memory = CourseMemory;
    fn memory(&self) -> CourseMemory {
        CourseMemory {
            cursor: self.cursor,
            last: self.last,
        }
    }
    fn set_memory(&mut self, m: &CourseMemory) {
        self.cursor = m.cursor;
        self.last = m.last;
    }
}

impl WheelInput for CourseInput {
    #[inline(always)]
    fn eval(&mut self, t: f64, z: &mut [f64], zdot: &mut [f64]) {
        let (s, v, _) = self.speed.state_from(&mut self.cursor, t);
        self.last = (t, s, v);
        let base = self.start + s;
        // One check for all wheels, then branch-free look-ups, one track at a time.
        let inside =
            base + self.x_range.0 >= self.inside.0 && base + self.x_range.1 <= self.inside.1;
        if inside && z.len() == self.wheels.len() && zdot.len() == self.wheels.len() {
            let (pl, pr) = (&self.course.left, &self.course.right);
            for &(i, k, x) in &self.pairs {
                let (j, tt) = pl.locate_inside(base + x);
                let (zl, sl) = pl.eval_at(j, tt);
                let (zr, sr) = pr.eval_at(j, tt);
                z[i] = zl;
                zdot[i] = sl * v;
                z[k] = zr;
                zdot[k] = sr * v;
            }
            for (p, list) in [
                (&self.course.left, &self.left_wheels),
                (&self.course.right, &self.right_wheels),
            ] {
                for &(i, x) in list {
                    let (zz, slope) = p.eval_inside(base + x);
                    z[i] = zz;
                    zdot[i] = slope * v;
                }
            }
        } else {
            for (i, &(x, on_left)) in self.wheels.iter().enumerate() {
                let p = if on_left {
                    &self.course.left
                } else {
                    &self.course.right
                };
                let (zz, slope) = p.eval(base + x);
                z[i] = zz;
                zdot[i] = slope * v;
            }
        }
    }

    fn travel(&mut self, t: f64) -> (f64, f64) {
        if self.last.0 == t {
            (self.last.2, self.start + self.last.1)
        } else {
            let (s, v, _) = self.speed.state_from(&mut self.cursor, t);
            (v, self.start + s)
        }
    }
}
