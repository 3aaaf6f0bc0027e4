//! Why a photo could not be measured ([`MeasureFailure`]): what failed, with the figures that
//! failed it and what they had to be, so that the message needs nothing else.

/// Why a photo could not be measured: what failed, with the figure that failed it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeasureFailure {
    /// The paper is too dark to tell ink from it.
    #[error(
        "the photo is too dark: its paper reaches {:.0} % of full scale (at least {:.0} % \
         needed); expose longer or light the tube",
        100.0 * white,
        100.0 * needed
    )]
    TooDark {
        /// The paper's brightness, 0 to 1.
        white: f64,
        /// The least brightness the paper needs.
        needed: f64,
    },
    /// Too few dots were found at all.
    #[error(
        "only {found} dark round dots found (at least {needed} needed); the photo's darkest \
         ink is {:.0} % below the paper's white (a dot needs {:.0} %): {}",
        100.0 * darkest_ink,
        100.0 * ink_needed,
        if darkest_ink < ink_needed {
            "out of focus, blurred or washed out by glare; focus on the sheet and light it evenly"
        } else {
            "the dark spots are not round dots standing alone: is the sheet the dot layout \
             (`lut target` without --report-grid), sharp and in view?"
        }
    )]
    TooFewDots {
        /// Dots found.
        found: usize,
        /// Dots needed: the first ring and the cap dot.
        needed: usize,
        /// The photo's darkest ink (a fraction of the paper's white): how far anything stands
        /// out from the paper.
        darkest_ink: f64,
        /// The ink a dot needs, the same fraction.
        ink_needed: f64,
    },
    /// No dot is ringed by the first ring.
    #[error(
        "the end cap's dot (phi 0) was not found: no dot is ringed by {columns} evenly spread dots \
         (the target's first ring){}",
        sizes(ring_sizes)
    )]
    NoCapDot {
        /// The target's columns.
        columns: usize,
        /// Ring sizes round some dot that the photo does show.
        ring_sizes: Vec<usize>,
    },
    /// The first ring has no dot clearly larger than the others.
    #[error(
        "the theta = 0 mark was not found: the first ring's largest dot has {ratio:.2} times \
         the median dot's area (the mark's dots have {mark:.2}); is the theta = 0 column in \
         view?"
    )]
    NoThetaMark {
        /// The largest area over the median.
        ratio: f64,
        /// What the mark's dots have.
        mark: f64,
    },
    /// Far more round spots than any sheet has.
    #[error(
        "{found} round spots found, more than the {most} a photo of the target can show: is \
         this a photo of the target?"
    )]
    TooManySpots {
        /// Spots found.
        found: usize,
        /// The most taken.
        most: usize,
    },
    /// The target is not of the dot layout.
    #[error("only the dot layout can be measured: the report's grid is read by hand")]
    ReportLayout,
}

fn sizes(ring_sizes: &[usize]) -> String {
    match ring_sizes {
        [] => "; is the end cap on and in view, and the sheet of the dot layout (`lut target` \
               without --report-grid)?"
            .into(),
        _ => format!(
            "; the photo shows rings of {} dots: does the geometry (--theta-step) match the \
             sheet photographed?",
            ring_sizes
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
