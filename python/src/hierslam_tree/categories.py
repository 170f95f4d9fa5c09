"""Human top categories of indoor classes: where a thing stands, then what it is for.

People sort the contents of a room first by *place*: the building's shell (walls,
floors, ceilings, doors, windows, stairs), the furnishings standing on the floor,
and the household objects fitted, placed, used and put away (living things and
food among them); then by *function*: seating, tables, beds, storage; fixtures
and lighting, kitchenware, appliances and electronics, textiles and clothing,
decoration books and leisure, containers tools and supplies.  WordNet's
hypernyms cut differently (a lamp is furniture, a pillow padding, a radiator a
device next to the fan), so these two tiers are defined here, once, by
WordNet's own evidence about a synset:

1. *landmarks*: each category owns a few synsets; a synset belongs to the
   category whose landmark is nearest above it on the hypernym graph (the most
   specific functional ancestor wins: a lamp is under "lamp" before
   "furniture", a refrigerator under "white goods" before "appliance");
2. else its *lexicographer file* (noun.person, noun.plant, noun.food ...);
3. else its *topic domain* (';c' in data.noun: botany, architecture, computer
   science), its *part holonyms* ('#p': a part takes the category of its
   whole) and keywords of its *gloss* ("worn on the feet", "used in preparing
   food"), in that order;
4. else a *weak* landmark (device, support, structure, artifact ...).

No class name and no dataset's grouping column is listed here.  ``PLACES`` are
the top split, each with its categories in a fixed order (``categories_of``);
``WAITING`` are the places that ``--hold`` keeps whole for some levels.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from .wordnet import WordNet


@dataclass(frozen=True)
class Category:
    """One function category: its place, landmarks and fallback evidence."""

    name: str
    place: str
    landmarks: tuple[str, ...] = ()      # synset offsets (nearest on the path wins)
    weak: tuple[str, ...] = ()           # generic landmarks: gloss, domain, holonyms first
    lexnames: tuple[str, ...] = ()       # lexicographer files that mean this category
    gloss: tuple[str, ...] = ()          # gloss keywords (word prefixes)
    domains: tuple[str, ...] = ()        # topic-domain synsets (';c')


BUILDING = "building structure"
FURNITURE = "furnishings"
OBJECTS = "household objects"

# The order is the order of the seed groups; within a place, of its categories.
CATEGORIES: tuple[Category, ...] = (
    # -- the building: the room's shell, what stays when the room is emptied -------------
    Category("walls floors and ceilings", BUILDING,
             landmarks=("03894379",    # partition (wall, divider)
                        "04362025",    # surface (floor, ceiling)
                        "04105893",    # room
                        "02913152",    # building
                        "04341414",    # structural member (beam, pillar, sill)
                        "03346455"),   # fireplace
             weak=("04341686",),       # structure
             gloss=("wall", "floor", "ceiling", "roof", "building", "architectur"),
             domains=("06123363",)),   # architecture
    Category("doors windows and stairs", BUILDING,
             landmarks=("03221720",    # door
                        "03224032",    # doorway
                        "04587648",    # window
                        "03391770",    # framework (door and window frames)
                        "04298308",    # stairway
                        "04047401",    # railing
                        "02796623",    # barrier
                        "04526241"),   # vent
             gloss=("door", "window", "stair", "step", "entrance")),
    # -- furnishings: what stands on the floor and holds people or things ---------------
    Category("seating", FURNITURE, landmarks=("04161981",),                 # seat
             gloss=("sitting", "sit on")),
    Category("tables and counters", FURNITURE,
             landmarks=("04379243", "03116530", "03179701"),   # table, counter, desk
             gloss=("table", "work surface", "writing surface")),
    Category("beds", FURNITURE,
             landmarks=("02818832", "02821943", "03731164"),   # bed, bedroom furniture, mattress
             gloss=("sleep",)),
    Category("storage furniture", FURNITURE,
             landmarks=("02933112",    # cabinet
                        "03015254",    # chest of drawers
                        "04550184",    # wardrobe
                        "03148324",    # cupboard
                        "04328946",    # storage space
                        "04190052",    # shelf
                        "02870880",    # bookcase
                        "04038727",    # rack
                        "03490884",    # hanger
                        "03525454",    # holder
                        "03405725"),   # furniture (what no landmark above names)
             weak=("04359589",         # support (racks and stands)
                   "03405265"),        # furnishing
             gloss=("furniture", "storage", "shelves", "drawers")),
    Category("large appliances", FURNITURE,
             landmarks=("04580493",),                   # white goods (refrigerator, washer)
             gloss=("home appliance",)),
    # -- household objects: what is fitted, placed, used and put away --------------------
    Category("fixtures and lighting", OBJECTS,
             landmarks=("03354613",    # fixture (plumbing, soap dish)
                        "02808440",    # bathtub
                        "03325088",    # faucet
                        "03944672",    # pipe
                        "03089014",    # conduit
                        "04372370",    # switch
                        "04548771",    # electrical outlet
                        "03180969",    # detector
                        "02694426",    # alarm
                        "04072193",    # regulator (thermostat)
                        "04041069",    # radiator
                        "03509025",    # heating system
                        "04263760",    # source of illumination (light, candle)
                        "03636248",    # lamp (the light source)
                        "03636649"),   # lamp (the furniture)
             gloss=("plumbing", "wiring", "water supply", "fixed to", "installed",
                    "illumination", "light bulb", "lighting")),
    Category("kitchenware", OBJECTS,
             landmarks=("04381994",    # tableware
                        "03621049",    # kitchen utensil
                        "03101986",    # cookware
                        "03133538",    # crockery
                        "03153375",    # cutlery
                        "03241496",    # drinking vessel
                        "03439064"),   # glassware
             gloss=("food", "drink", "cook", "kitchen", "eating", "serving", "coffee", "tea",
                    "beverage", "liquids")),
    Category("appliances and electronics", OBJECTS,
             landmarks=("03528263",    # home appliance
                        "02729837",    # appliance (durables)
                        "03277771",    # electronic device
                        "03278248",    # electronic equipment
                        "03269401",    # electrical device
                        "03082979",    # computer
                        "03508101",    # heater
                        "03699975"),   # machine
             gloss=("electronic", "electric", "computer", "signals", "battery", "digital"),
             domains=("06128570",)),   # computer science
    Category("textiles and clothing", OBJECTS,
             landmarks=("03309808",    # fabric
                        "03051540",    # clothing
                        "03381126",    # footwear
                        "03380867",    # footwear (covering)
                        "03502509",    # headdress
                        "02820210",    # bedclothes
                        "03873064",    # padding (pillow, cushion)
                        "03366823",    # floor cover
                        "04580298",    # white goods (linen)
                        "03151077",    # curtain
                        "02851099"),   # blind
             gloss=("cloth", "fabric", "worn", "wear", "garment", "textile", "cushion")),
    Category("decoration books and leisure", OBJECTS,
             landmarks=("03169390",    # decoration
                        "04076846",    # representation (picture, statue)
                        "02743547",    # art
                        "04522168",    # vase
                        "03773035",    # mirror
                        "04437953",    # timepiece (clocks)
                        "03964744",    # plaything
                        "04285146",    # sports equipment
                        "03414162",    # game equipment
                        "03800933",    # musical instrument
                        "02870092",    # book (the object)
                        "02870526",    # book (bound sheets)
                        "14974264",    # paper
                        "04217882"),   # signboard
             lexnames=("communication",),   # written things: signs, cards, calendars
             gloss=("decorat", "ornament", "beautif", "play", "game", "sport", "music",
                    "toy", "printed", "written", "writing", "paper", "read")),
    Category("containers tools and supplies", OBJECTS,
             landmarks=("03039947",    # cleaning implement
                        "03040587",    # cleansing agent
                        "04447443",    # toiletry
                        "04451818",    # tool
                        "03563967",    # implement
                        "03094503"),   # container
             weak=("03183080",         # device
                   "00021939"),        # artifact
             gloss=("clean", "wash", "toilet", "tool", "container", "carry", "hold")),
    Category("living things and food", OBJECTS,
             landmarks=("00007846",    # person
                        "00015388",    # animal
                        "00017222",    # plant
                        "00021265"),   # food
             lexnames=("person", "body", "animal", "plant", "food"),
             gloss=("plants are", "plant", "flower"),
             domains=("06066555",)),   # botany
)

# The places that can wait (``--hold N``): the household objects stay one node for N
# more levels while the room's layout (building and furnishings) is told apart into its
# categories and their WordNet groups; the objects, clutter that covers few pixels
# each, are split by function on the finer levels below.
WAITING = (OBJECTS,)

PLACES: tuple[str, ...] = tuple(dict.fromkeys(c.place for c in CATEGORIES))
BY_NAME = {c.name: c for c in CATEGORIES}
DEFAULT = BY_NAME["containers tools and supplies"]    # an artifact with no evidence at all
_WORD = re.compile(r"[a-z]+")


def categories_of(place: str) -> list[str]:
    """The function categories of one place, in their fixed order."""
    return [c.name for c in CATEGORIES if c.place == place]


def _distances(wn: WordNet, offset: str) -> dict[str, int]:
    """Every hypernym ancestor of ``offset`` (itself included) with its fewest steps up."""
    dist, frontier, d = {offset: 0}, [offset], 0
    while frontier:
        d += 1
        nxt = []
        for o in frontier:
            for h in wn.synset(o).hypernyms:
                if h not in dist:
                    dist[h] = d
                    nxt.append(h)
        frontier = nxt
    return dist


def _nearest(dist: dict[str, int], attr: str) -> tuple[Category, str] | None:
    """(category, landmark) of the nearest landmark of kind ``attr`` ("landmarks" or
    "weak") in ``dist``; at equal steps the category listed first."""
    best = None
    for i, c in enumerate(CATEGORIES):
        for lm in getattr(c, attr):
            if lm in dist and (best is None or (dist[lm], i) < best[0]):
                best = ((dist[lm], i), c, lm)
    return None if best is None else best[1:]


def _by_gloss(text: str) -> Category | None:
    """The first category one of whose keywords starts a word of ``text``."""
    words = _WORD.findall(text.lower())
    joined = " " + " ".join(words)
    for c in CATEGORIES:
        for k in c.gloss:
            if (" " + k) in joined:
                return c
    return None


def _own_gloss(gloss: str) -> str:
    """The definition part of a gloss (examples in quotes dropped)."""
    return gloss.split('"')[0]


def _by_context(wn: WordNet, offset: str) -> Category | None:
    """Domain, part-holonym and gloss evidence, for synsets with no specific landmark."""
    s = wn.synset(offset)
    for d in s.domains:
        for c in CATEGORIES:
            if d in c.domains:
                return c
    for h in s.holonyms:                       # a part takes its whole's category
        whole = _nearest(_distances(wn, h), "landmarks")
        if whole is not None:
            return whole[0]
    return _by_gloss(_own_gloss(s.gloss))


def classify(wn: WordNet, offset: str | None) -> tuple[Category, str | None]:
    """The function category of a synset and the landmark that decided it (if one did).

    ``offset`` None is a name WordNet lacks: an artifact with no evidence.
    """
    if offset is None:
        return DEFAULT, None
    s = wn.synset(offset)
    dist = _distances(wn, offset)
    strong = _nearest(dist, "landmarks")
    if strong is not None:
        return strong
    for c in CATEGORIES:
        if s.lexname in c.lexnames:
            return c, None
    found = _by_context(wn, offset)
    if found is not None:
        return found, None
    return _nearest(dist, "weak") or (DEFAULT, None)


def category_of(wn: WordNet, offset: str | None) -> Category:
    """The function category of a synset (``None``: a name WordNet lacks, an artifact)."""
    return classify(wn, offset)[0]


def nearest_landmark(wn: WordNet, offset: str) -> str | None:
    """The nearest landmark of any category, strong or weak, above ``offset``."""
    dist = _distances(wn, offset)
    hits = [(dist[lm], lm) for c in CATEGORIES for lm in c.landmarks + c.weak if lm in dist]
    return min(hits)[1] if hits else None


def has_landmark(wn: WordNet, offset: str) -> bool:
    """Whether a category's (strong) landmark is above ``offset``."""
    return _nearest(_distances(wn, offset), "landmarks") is not None


def specialist(wn: WordNet, offset: str) -> bool:
    """Whether the synset is filed under a topic domain that no category names."""
    known = {d for c in CATEGORIES for d in c.domains}
    return any(d not in known for d in wn.synset(offset).domains)


def place_of(wn: WordNet, offset: str | None) -> str:
    """The place (top group) of a synset."""
    return category_of(wn, offset).place
