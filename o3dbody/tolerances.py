"""The numbers behind the rules, each with its reason, in one place.

Two scales run through every stage (both known before any rule runs):

- ``s``, the working point spacing (about 5 mm on an adult at working
  density): slab thicknesses, link distances and margins are multiples of it
  (``*_FACTOR``, ``*_SPACINGS``), so a rule sees the same number of points
  whatever the body's size or the scanner's density;
- ``H``, the stature in metres: where on the body a rule searches, as a
  fraction of it (``*_LEVEL``, ``*_WINDOW``: measured from the lowest point,
  so 0.5 is half-way up), so children and adults alike are searched in the
  same anatomical places.

Fractions marked "MakeHuman" in :data:`RULES` were measured on the bundled
MakeHuman bodies by ``tools/calibrate.py`` (the mean over the bodies); they
are proportions of the body's own sections, not per-body fits.

Confidence
----------
A landmark's ``confidence`` in [0, 1] is an ordinal grade of how directly its
rule reads the point off the data, not a calibrated probability. The grades
(:data:`CONFIDENCE`) from most to least direct:

=========  ==================================================================
1.0        an extreme of the whole data (the calvaria)
0.9        an extreme of a segmented part or of one section (shoulders,
           finger and toe tips)
0.85       the first section where a profile settles (the neck)
0.8        a surface point at a joint section found from a clear minimum or
           boundary of its limb's profile (wrist, thigh)
0.7        the extreme of a section profile over a stretch of the body, or a
           surface point at a joint placed by proportion (chest, waist,
           pelvis, elbow, knee, ankle, mid-upper-arm)
0.6        a class III point half-way between two others (forearm,
           mid-thigh, calf)
0.5        a weak profile feature (under-breast), or a gap point whose apex
           the data did not show (moved from the ray pair onto the plane)
0.3        the data ends before the point (a hand whose fingers the scan
           lost: the tip is where the data stops); the floor of the armpit
           and crotch grades
0.2        estimated: read at a joint its rule could not place, which was
           estimated from other points by a proportion (listed under
           ``estimated`` in body.json)
=========  ==================================================================

The armpit and crotch get ``1 - t / (RAYPAIR_CONFIDENCE_SCALE * H)`` from the
thickness ``t`` of their ray pair (a thin gap is a clear one), at least 0.3.
"""

from __future__ import annotations


# --------------------------------------------------------------------------- sections

#: Default slab thickness in spacings. Thicker slabs give more points per unit
#: of contour (fewer gaps, better averaging); thinner ones less blur where the
#: surface is oblique to the plane. 2 spacings give ~2-3 points per spacing of
#: contour on a working-density cloud.
THICKNESS_FACTOR = 2.0
#: Link distance of a section's loops, in spacings: two loops closer than
#: this merge into one (the armpit / crotch detection resolution).
GAP_FACTOR = 2.5
#: Grid cell of the spanning-tree nodes that order open arcs and patches, in
#: spacings.
CELL_FACTOR = 1.5
#: Width of the contour smoothing (Gaussian sigma, arc length) in units of the
#: band's RMS noise across the contour (never below one spacing).
SMOOTH_FACTOR = 4.0
#: Components with fewer points are noise, not loops.
MIN_LOOP_POINTS = 6
#: Smallest loop that counts as a limb in a horizontal slab, in points (a
#: finger tip or a few stray points are smaller).
MIN_BLOB = 12
#: No finger tip lies further from its armpit than this many times the
#: armpit's height above the crotch (MakeHuman bodies 1.13-1.51, arms down
#: or out; a foot 2.6): an arm part reaching further has run on into a leg.
FINGER_REACH = 2.2
#: ... and none stops short of this many (its finger tip from its armpit):
#: an arm part that does stopped where the scan never saw between forearm
#: and hip (a depth camera at one height sees that gap edge-on), and its
#: tip, wrist and elbow lie on the upper arm. At seed 1410 7 of 56 Kinect
#: arms reached 0.48-0.87 (wrists 32-162 mm off), the other Kinect, booth and
#: heavy-noise arms 0.97-1.48 (the heavy-noise ones 1.09 or more).
ARM_REACH_MIN = 0.9
#: An arm loop lies beside the torso: it reaches over the torso's width by
#: at most this share of its own width.
LATERAL_OVERLAP = 0.25

# --------------------------------------------------------------------------- the body's centre line

#: Levels (stature fractions) of the waist slabs whose widest loop gives the
#: body's centre line (below the elbows' usual height, above the hands).
CENTRE_LINE_LEVELS = (0.58, 0.6, 0.62, 0.64)
#: The centre line leans from this level up to the calvaria (a body leaning
#: sideways, an up axis a few degrees off) ...
LEAN_LEVEL = 0.61
#: ... by at most this much x per unit of height (11 degrees).
LEAN_LIMIT = 0.2

# --------------------------------------------------------------------------- class I

#: Top band whose points give the calvaria, in spacings (one stray point on
#: the crown is not the top).
CALVARIA_BAND = 1.5
#: An open crown: the cap within CALVARIA_CAP (stature) of the top gives a
#: paraboloid whose vertex, farther than CALVARIA_HOLE spacings from every
#: cap point, is the calvaria.
CALVARIA_CAP, CALVARIA_HOLE = 0.02, 3.0
#: Armpits: horizontal cuts from this level down to ARMPIT_LOWEST (an arm
#: loop never separates above the shoulders or below the waist).
ARMPIT_HIGHEST, ARMPIT_LOWEST = 0.93, 0.50
#: An arm loop must stay apart from the torso for this many cuts below (a
#: hand brushing the hip is not an arm).
ARM_APART_CUTS = 3
#: The arm branch is followed up to this many cuts to where it joins the torso.
ARMPIT_JOIN_CUTS = 11
#: Where the arm's branch ends before it joins the torso, the join is sought
#: again from up to this many cuts further down.
ARMPIT_RETRY_CUTS = 3
#: Bisections between the last separated and the first joined cut.
GAP_BISECTIONS = 3
#: The ray pairs scan the gap widened by this many spacings either side.
GAP_MARGIN_SPACINGS = 3.0
#: Ray-pair confidence: the pair's thickness relative to this fraction of the
#: stature (see the module docstring).
RAYPAIR_CONFIDENCE_SCALE = 0.1
#: Crotch: the two leg loops are picked up at the first of these levels that
#: shows two (shins first: apart on nearly every stance; thighs last, for
#: scans whose legs a camera cut off).
CROTCH_START_LEVELS = (0.25, 0.2, 0.15, 0.12, 0.3, 0.35, 0.4)
#: ... and followed up to this level.
CROTCH_HIGHEST = 0.7
#: Where the floor was estimated under legs a camera cut off, the leg loops
#: are last sought this many spacings above the lowest point seen (the cut):
#: a child's legs cut 130 mm under the crotch lay above every share of the
#: stature tried, under a floor estimated 0.1 m too low.
CROTCH_CUT_ABOVE = 2.0
#: The joined loop at the crotch has no front/back ray pairs (the perineum's
#: front or back unseen): the pairs are sought this many cuts higher (the
#: landmark keeps the join's height, at half the confidence).
CROTCH_UNSEEN_CUTS = 8
#: Inner thighs touching below the crotch: a joined loop that splits again
#: into a left and a right loop within this height (stature fraction) ...
CROTCH_RESPLIT_WINDOW = 0.05
#: ... each holding at least this share of the joined loop's points.
CROTCH_RESPLIT_SHARE = 0.25
#: Thighs touching below the crotch (no gap between the legs up to near the
#: knees): the mid-line's ray pairs are followed down from CONTACT_TOP of
#: the stature; the pelvis's depth there is the largest over its top
#: CONTACT_TOP_WINDOW; the crotch is the first level below CONTACT_DEPTH of
#: it where the depth falls by less than CONTACT_FLAT per unit of height
#: over the next CONTACT_WINDOW (the grooves between touching thighs keep a
#: steady depth, the perineum's fall has ended), at least CONTACT_ABOVE
#: (stature) above where the legs' loops join.
CONTACT_TOP, CONTACT_TOP_WINDOW, CONTACT_DEPTH = 0.58, 0.04, 0.7
CONTACT_FLAT, CONTACT_WINDOW, CONTACT_ABOVE = 0.25, 0.018, 0.015
#: ... unless the mid-line shows no pair over CONTACT_GAP (stature): a gap
#: between the legs (shorter runs are a scan's holes at the grooves' bottoms).
CONTACT_GAP = 0.03
#: ... and where no level has CONTACT_WINDOW's seen levels below it (a scan
#: that saw the grooves at one level in three), this many seen levels
#: within twice CONTACT_WINDOW below make its window.
CONTACT_SPARSE = 3
#: The depth profile is a running median over this many seen levels either
#: side (a scan's stray pairs in a hole at the mid-line are not the depth).
CONTACT_MEDIAN = 2
#: A level's depth must follow from the last plausible one above it: within
#: CONTACT_JUMP of the stature, or CONTACT_SLOPE per unit of height across a
#: hole (the perineum's steepest fall is ~7).
CONTACT_JUMP, CONTACT_SLOPE = 0.04, 4.0
#: The gap's apex (the contract's armpit and crotch) is searched from this
#: far below the last separated section to this far above it (stature).
APEX_BELOW, APEX_ABOVE = 0.01, 0.06
#: A downward-facing ceiling point has a normal's y below minus this.
APEX_CEILING_NORMAL = 0.5
#: Facing walls closer than this many spacings are a closed crease.
APEX_CREASE_SPACINGS = 3.0
#: Half-depth (spacings) of the coronal band whose wall tops bound an apex a
#: scan did not see (calibrated on the dev bodies' booth scans).
APEX_WALL_BAND = 2.0
#: ... its points linked within this many spacings to the walls at the
#: bottom of the search.
APEX_WALL_LINK = 3.0
#: Where a scan saw no ceiling over the gap in the coronal plane, the gap is
#: followed up its two walls (points within APEX_VAULT_BAND spacings of the
#: plane under an arm, APEX_WALL_BAND at the crotch, over the gap widened by
#: APEX_VAULT_PAD spacings), each fitted by a
#: line over its top APEX_VAULT_FIT spacings; the apex is the vault's
#: highest downward-facing point in the band, or half the gap's last width
#: above its top (a half-circle vault), for gaps up to 2 APEX_VAULT_REACH
#: spacings wide (class_one._vault_top).
APEX_VAULT_BAND, APEX_VAULT_PAD, APEX_VAULT_FIT, APEX_VAULT_REACH = 5.0, 3.0, 6.0, 5.0
#: ... the walls climbed in bins of one spacing, up to this many bins in a
#: row without a point skipped, a wall's edge moving at most
#: APEX_VAULT_STEP spacings from one bin to the next.
APEX_VAULT_MISS, APEX_VAULT_STEP = 2, 2.0
#: The crotch's vault unseen in the coronal plane: the mid-sagittal section
#: (points within a spacing of the apex's x, not side walls) still shows
#: the perineum in front of and behind it. Where its nearest seen stretches
#: on either side lie less than APEX_CHORD_GAP of the stature apart, the
#: chord between them at the plane is the apex's height, in place of the
#: half circle over the walls (chosen on bench_measure's 58 table scans,
#: seeds 300-480: crotch height |error| p90 11.1 -> 7.1 mm, 13 scans moved,
#: the four of 10-12 mm down to 2-6; the chords that spanned 0.07 of the
#: stature or more crossed the whole saddle, 21 mm high on m_slim_tall).
APEX_CHORD_GAP = 0.055
#: Shoulder points: the sagittal cut through the armpit, within this depth
#: (stature) of the armpit's and this height above it.
SHOULDER_CUT_DEPTH, SHOULDER_CUT_HEIGHT = 0.1, 0.15
#: Neck: cuts stop this far (stature) below the calvaria.
NECK_TOP_MARGIN = 0.04
#: A neck whose perimeter never falls to RULES["neck_drop"] of the
#: shoulders' (short and thick, a hair bun, noise): the first cut within
#: NECK_REACH (stature) above the shoulders whose perimeter has done all but
#: NECK_MIN_TOL of its fall to its minimum there (chosen on the 18 rest and
#: posed bodies: errors within 15 mm of the neck joint's height).
NECK_REACH, NECK_MIN_TOL = 0.10, 0.15
#: The cuts have left the neck for the head once the perimeter (median of
#: 3 cuts) has risen this share above its lowest so far (the jaw): a
#: settling found later
#: would be the head's (c_girl_8y_abd25 booth scan seed 354: a cut that
#: caught part of the head, 0.133 m, passed the drop test 112 mm above the
#: neck); then the fallback above takes the neck.
NECK_RISE = 0.15
#: Toe tips: among the leg points this low (stature).
FOOT_HEIGHT = 0.06

# --------------------------------------------------------------------------- segmentation

#: Going down, the parts are followed until this far (stature) below the
#: lowest arm loop (below the hands nothing is left to follow).
SEGMENT_BELOW_HANDS = 0.05
#: Pieces appearing from nowhere take the part of the nearest point within
#: this distance (stature), else the torso's.
SEGMENT_ADOPT = 0.05

# --------------------------------------------------------------------------- class II / III

#: Torso class II/III: the body's mid-line band (stature) of the cuts whose
#: back and front points are the profiles.
TORSO_MIDLINE_BAND = 0.03
#: The chest is the most forward section in the top CHEST_SPAN of the
#: crotch-armpit height; the waist the most backward one above WAIST_FLOOR
#: of it.
CHEST_SPAN, WAIST_FLOOR = 0.35, 0.25
#: Arm centreline: slabs from ARM_FROM to ARM_TO of the armpit-finger tip
#: line (past the shoulder's bulge, before the hand), ARM_SLAB_SPACINGS thick.
ARM_FROM, ARM_TO, ARM_SLAB_SPACINGS = 0.06, 0.74, 3.0
#: Refits of each arm segment use its middle: the upper arm from
#: UPPER_ARM_FIT[0] to [1] of its length, the forearm FOREARM_FIT.
UPPER_ARM_FIT, FOREARM_FIT = (0.15, 0.85), (0.15, 0.5)
#: Wrist: searched from WRIST_FROM to WRIST_TO upper-arm lengths beyond the
#: elbow (the forearm is 0.9-1.1 of it), never past WRIST_HAND_LIMIT of the
#: elbow-finger tip length (a scan may have lost the fingers).
WRIST_FROM, WRIST_TO, WRIST_HAND_LIMIT = 0.6, 1.3, 0.9
#: An arm is bent at the elbow when the two segments fitted to its
#: centreline meet at this angle or more (degrees) between BENT_ELBOW_FROM
#: and BENT_ELBOW_TO of the armpit-finger tip length; otherwise it is
#: near-straight (its sharpest kink is the hand's, not the elbow's). The
#: bundled bodies' bent elbows (36-42 degrees) lie at 0.31-0.36.
BENT_ARM_DEG, BENT_ELBOW_FROM, BENT_ELBOW_TO = 20.0, 0.22, 0.48
#: A near-straight arm's axis: the line through its section centres from
#: STRAIGHT_AXIS[0] to [1] of the armpit-finger tip length (upper arm and
#: forearm, not the hand); its wrist is searched from STRAIGHT_WRIST[0] to
#: [1] of that length.
STRAIGHT_AXIS, STRAIGHT_WRIST = (0.1, 0.65), (0.5, 0.9)
#: The forearm's girth sections keep points within this radius (stature).
FOREARM_RADIUS = 0.06
#: A limb section counts towards the narrowest one only if its points cover
#: this share of the directions around its centre (a scan's hole leaves a
#: short hull: a false narrowest section).
SECTION_COVERAGE = 0.75
#: The hand begins where the girth passes this many times the minimum.
HAND_WIDENS = 1.15
#: A class II/III limb point is the surface point of its joint's section
#: farthest in its direction, within this radius (stature) of the joint ...
SURFACE_RADIUS = 0.06
#: ... on a leg's section (thighs are wider than arms).
LEG_SURFACE_RADIUS = 0.1
#: A hand shorter than this fraction of the forearm lost its fingers.
SHORT_HAND = 0.6
#: Shin: the thinnest sections between these levels (stature).
SHIN_LOW, SHIN_HIGH = 0.05, 0.16
#: The thigh section lies this far (stature) below the crotch.
THIGH_DROP = 0.02

# --------------------------------------------------------------------------- confidences

#: The confidence grades (see the module docstring).
CONFIDENCE = {
    "extreme": 1.0,        # calvaria
    "part_extreme": 0.9,   # shoulders, finger and toe tips
    "settled": 0.85,       # neck
    "joint_boundary": 0.8,  # wrist, thigh
    "profile": 0.7,        # chest, waist, pelvis, elbow, knee, ankle, mid-upper-arm
    "between": 0.6,        # forearm, mid-thigh, calf
    "weak": 0.5,           # under-breast; a gap apex the data did not show
    "cut_off": 0.3,        # the data ends before the point; floor of the ray-pair grade
    "estimated": 0.2,      # estimated from other points by a proportion (body.json "estimated")
}

#: Proportions that estimate a joint its rule could not place (MakeHuman
#: means over the 11 rest bodies; skeleton.estimate): the hip beside the
#: crotch (sd 0.004 of the stature); the shoulder point above the armpit
#: (0.040, sd 0.007); the wrist along the armpit-finger tip line of a
#: straight arm (0.69-0.73); the ankle joint above the sole (0.042, sd
#: 0.0014); a leg whose points come this close (stature) to the sole shows
#: its foot; an estimated limb joint is the centre of its section's points
#: within "limb_reach" (stature).
#: The height above the floor of the armpits' sections (the first joined
#: section above each arm's gap, as found), a fraction of the stature
#: (MakeHuman 0.749, sd 0.004 over the 11 rest bodies): where the feet are
#: out of view the floor, and the stature, are estimated from it.
ARMPIT_HEIGHT = 0.749
#: A floor so estimated that lies more than this share of the scan's height
#: above its lowest point says the top is no crown either (the head cut
#: off: the three m_slim_tall bodies' depth-camera scans, seeds 1400 and
#: 1406, 0.07-0.18); up to it the lowest point is the sole, as where the
#: estimate lies under it (0.05 is 3 sd of the armpit's height, 0.004 of
#: the stature, over 0.251: a whole body whose feet were misjudged out of
#: view).
FLOOR_UNSEEN_MARGIN = 0.05

#: The ankle joint's height above the sole, a fraction of the stature
#: (MakeHuman 0.042, sd 0.0014 over the 11 rest bodies; 0.0417 over the
#: calibration bodies alone): the height of every ankle joint whose foot
#: stands on the sole plane, found or estimated. The foot's own shape says
#: less: where its section starts to run forward (RULES["ankle_depth"])
#: lies 5-14 mm above the rig's ankle on the men, up to 10 mm below it on
#: the women (ankle height on the held-out bodies, median / p90 mm: meshes
#: 3.9 / 9.7 there, 2.7 / 8.4 here; scans 5.5 / 11.7 and 2.2 / 6.8).
ANKLE_HEIGHT = 0.042

ESTIMATES = {"hip_lateral": 0.062, "shoulder_above_armpit": 0.040, "wrist_along_arm": 0.71,
             "ankle_height": ANKLE_HEIGHT, "feet_in_view": 0.03, "limb_reach": 0.08}

# --------------------------------------------------------------------------- joints

#: The proportions and section rules behind the joints. Fractions marked
#: "MakeHuman" were measured on the bundled MakeHuman bodies (mean over the
#: bodies, see tools/calibrate.py).
RULES = {
    # Neck: horizontal cuts upwards from the shoulder points; once the
    # perimeter has fallen below NECK_DROP of the shoulder-level perimeter,
    # the first cut whose perimeter falls by less than NECK_SETTLE per unit
    # of height is the neck section (the paper's "difference of perimeter
    # smaller than a threshold"); the neck's height is where the fall rate
    # crosses NECK_SETTLE between that cut and the one below.
    "neck_drop": 0.6,
    "neck_settle": 5.5,
    # Neck joint depth inside that section, back (0) to front (1): the
    # cervical spine lies behind the section's centre (MakeHuman).
    "neck_depth": 0.33,
    # The foot's rise: walking down the shin, the first horizontal section
    # whose front-back depth reaches ANKLE_DEPTH times the shin's smallest
    # depth (the section starts to run forward into the foot). The knee
    # hangs on it; the ankle joint is there only on a foot off the sole
    # (otherwise ANKLE_HEIGHT).
    "ankle_depth": 1.5,
    # Elbow: the bend of the arm's centreline, moved back along the bend's
    # bisector by ELBOW_BACK of the stature (MakeHuman 0.004).
    "elbow_back": 0.004,
    # ... on a near-straight arm, ELBOW_FRACTION of the way from the shoulder
    # joint to the wrist: the upper arm's share of the arm (MakeHuman 0.505,
    # 0.479-0.528 over the 11 rest bodies' bone lengths).
    "elbow_fraction": 0.505,
    # Wrist: the distal end of the forearm's plateau of near-minimal girth
    # (girth within WRIST_PLATEAU of the minimum) before the hand widens.
    "wrist_plateau": 1.06,
    # ... moved back towards the elbow by WRIST_BACK of the stature: the
    # plateau ends a few mm beyond the rig's wrist (the calibration bodies'
    # meshes: 3.6 mm, 0.0023 of the stature, on every one of their arms).
    "wrist_back": 0.0023,
    # Knee: height between the hip joint and the foot's rise (MakeHuman
    # 0.49; an estimated knee: between the hip and the ankle joint).
    "knee_fraction": 0.49,
    # ... and in depth at KNEE_DEPTH of that section from its back
    # (MakeHuman 0.52: the joint is in front of the section's centroid).
    "knee_depth": 0.52,
    # Hip (femoral head): above the crotch by HIP_UP of the stature; laterally
    # halfway between the centre of the thigh section just below the crotch
    # (HIP_THIGH_DROP of the stature below it) and the leg's mechanical axis
    # (ankle-knee line) at that height; in depth at HIP_DEPTH of that thigh
    # section from its back (MakeHuman: 0.053, 0.285).
    "hip_up": 0.053,
    "hip_thigh_drop": 0.03,
    "hip_depth": 0.285,
    # Shoulder (gleno-humeral): at SHOULDER_HEIGHT of the way from the
    # armpit up to the shoulder point; laterally on the upper arm's axis (the
    # line through its section centres) at that height; in depth at
    # SHOULDER_DEPTH of the sagittal section through the armpit, from its
    # back (MakeHuman: 0.57, 0.54).
    "shoulder_height": 0.57,
    "shoulder_depth": 0.54,
    # Spine joints on horizontal torso sections at the body's centre line:
    # chest (upper thoracic) CHEST_DROP of the stature below the armpits'
    # apexes (MakeHuman 0.0066, the 18 rest bodies' mean; -0.008 to 0.020
    # over them: men's sits lower); waist (lumbar) at WAIST_LEVEL of the way
    # from the crotch up to the armpits; depths from the back (MakeHuman:
    # 0.526; 0.22, 0.19).
    "chest_drop": 0.0066,
    "chest_depth": 0.22,
    "waist_level": 0.526,
    "waist_depth": 0.19,
    # Pelvis: between the hip joints, raised by PELVIS_UP of the stature
    # (MakeHuman 0.006).
    "pelvis_up": 0.006,
    # Toe joint (ball of the foot): TOE_FRACTION of the way from the ankle
    # joint to the toe tip (horizontally), TOE_HEIGHT of the stature above
    # the sole (MakeHuman 0.33, 0.023).
    "toe_fraction": 0.33,
    "toe_height": 0.023,
}

#: Spine joints: the torso points within this x band (stature) of the centre
#: line give a section's depth.
SPINE_BAND = 0.012
#: Shin axis: the section centres from SHIN_AXIS_BELOW below the shin's
#: thinnest section to SHIN_AXIS_ABOVE above it (stature).
SHIN_AXIS_BELOW, SHIN_AXIS_ABOVE = 0.02, 0.05
#: The hip's lateral position follows the leg's mechanical axis only when
#: the knee is this far (stature) above the ankle.
MECHANICAL_AXIS_MIN = 0.05
#: The upper arm's axis gives the shoulder's x only when it rises by this
#: much per unit length (an arm raised level says nothing about it).
UPPER_ARM_MIN_RISE = 0.3
#: The shoulder's sagittal depth section must span this depth (stature).
SHOULDER_MIN_DEPTH = 0.04

# --------------------------------------------------------------------------- wire frame

#: How far (metres) a section's contour may reach from its plane's origin,
#: per part: points beyond belong to another part (an arm beside the torso,
#: the other foot). Absolute, not stature-relative: every adult's sections
#: fit well inside, and a child's only more so.
SECTION_REACH = {"torso": 0.45, "head": 0.25, "arm": 0.16, "leg": 0.25, "foot": 0.14}
#: A scan without a floor: its lowest point lies this many working spacings
#: above the hidden soles. Calibrated so that a floorless scan's heights
#: agree with the same scan's from its floor (24 pairs: the 8
#: measurement-calibration bodies, seeds 400-407 / 410-417 in mm, 420-427 in
#: m): at 1.6 (fitted earlier to the stature, which buried the scans' ~1.5 mm
#: low head top in the sole) floorless heights read ~2.2 mm high, the
#: statures 2.6-3.3; at 1.0 the statures differ by 0.3-0.95 mm.
SOLE_HIDDEN = 1.0
#: A mesh shows its soles where the faces lying flat (normal within 60
#: degrees of vertical) within 2 working spacings of its lowest vertex
#: cover this share of the stature squared: 0.003-0.008 on the 20 bundled
#: bodies with soles (80-255 cm^2), 0 on the 9 booth-finished ones, whose
#: soles were cut open (o3dbody.testing.remesh.booth_remesh).
SOLE_SEEN = 0.0005
#: A scan's head top: the vertex of the paraboloid through the points within
#: this much (stature) of the highest, at least CROWN_MIN_POINTS of them.
#: The highest points lie under the crown where a booth's top sensors look
#: at it edge-on (sensors at 1.5 m) and above it where the noise is heavy.
#: Calibrated on 348 scans of the 29 bodies (booth, heavy noise: seeds
#: 300-302; booth, floorless, tilted: 305, 308) against the source body's
#: calvaria: stature |error| median / p90 from 2.9 / 8.9 mm (the top-3 mean)
#: to 1.5 / 4.3 (flat, 4.2-4.3, from 0.5 to 0.7 %); held out (booth,
#: floorless: 1407-1409, 174 scans) 4.4 / 9.4 -> 1.1 / 4.6.
CROWN_CAP, CROWN_MIN_POINTS = 0.006, 20
#: A leg's contour keeps to its side of the mid-sagittal plane, this many
#: working spacings off it (touching thighs: the two tubes must not cross,
#: and an edit that grows one thigh needs a few mm to carry the other clear:
#: at 0.1 the thigh x1.2 edits of the touching-thigh bodies still crossed).
LEG_APART = 0.5
#: A torso ring between the waist and the chest that reaches past an
#: armpit's sagittal plane this many working spacings outwards is cut again
#: at that plane (an arm touching the torso there has its inner points
#: labelled torso: m_muscular_abd20's ring bulged 12 cm into the left arm,
#: the unedited sweep crossed itself on 94 triangles).
ARM_APART = 0.5
#: The gap under an arm (the arm root's hinge) is looked for in a horizontal
#: slab within HINGE_REACH of the armpit and HINGE_DEPTH of its depth (m).
HINGE_REACH, HINGE_DEPTH = 0.12, 0.03
#: The instep clip plane: the shin's points within INSTEP_REACH (m) of the
#: ankle's vertical line.
INSTEP_REACH = 0.15
