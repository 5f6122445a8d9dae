// dermis-bench study: the paper's Figure 2 as a measured study. The reference is the random
// walk on the displaced head (the truth asset: dermis-preprocess truth); the contestants
// render the same smooth surface with the maps made from the same relief and medium
// (wavelength with the convolution maps and, in the close-up, the simulate route's; one normal
// map; mesh normals; the dipole) and the walk itself at lower budgets. Per view it measures
// error against time (relMSE linear and after the display transform, band-pass error per
// colour channel) and writes the images, error maps, plots, summary.md and summary.json.
#pragma once

#include <string>
#include <vector>

namespace dermis::bench {

struct StudyOptions {
    std::string outputDir = "dermis-study";
    std::string truthDir; // "" : <outputDir>/truth (made, or reused when up to date)
    bool quick = false;   // CI: small maps and images, physical assertions only
    int threads = 0;
    int referenceSpp = 0;           // per half; 0: the study's own (grown until its noise is small)
    double referenceCap = 0;        // seconds per view the reference may take; 0: the default
    std::vector<std::string> views; // closeup, face, backlit; empty: all
    std::vector<std::string> methods; // contestant ids; empty: all
    // Reuse each view's reference from an earlier run into the same folder when what it
    // depends on (the truth asset, the view, the reference budget) is unchanged: its time is
    // then the earlier run's.
    bool reuseReference = false;
};

// Returns the exit status: 0 done (quick: every assertion held), 1 a failure (the reference
// too noisy to judge, an assertion, a missing input), with the reason printed and, where the
// study got that far, written into the summary.
int runStudy(const StudyOptions& options);

} // namespace dermis::bench
