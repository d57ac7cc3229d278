# @package env.sim
# merge_eidm with limits on MI, DSA and AA (15 lanes, as TD3LVSL controls): the wider
# controlled area that lets limits step speeds down gradually towards the weave.
scenario: merge
driver: eidm
controlled_areas: [MI, DSA, AA]
