<?xml version="1.0" encoding="UTF-8"?>
<!-- The four vehicle types of the paper's Table I, drawn with probabilities 0.1, 0.1, 0.4, 0.4.
     speedFactor normc(1, 0.1) bounded to [0.2, 2] as in the authors' route file. -->
<routes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
        xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/routes_file.xsd">
    <vTypeDistribution id="mix">
        <vType id="type1" length="8.0" carFollowModel="Krauss" speedFactor="normc(1,0.1,0.2,2)" lcSpeedGain="1.0" probability="0.1"/>
        <vType id="type2" length="8.0" carFollowModel="IDM"    speedFactor="normc(1,0.1,0.2,2)" lcSpeedGain="0.8" probability="0.1"/>
        <vType id="type3" length="3.5" carFollowModel="Krauss" speedFactor="normc(1,0.1,0.2,2)" lcSpeedGain="1.0" probability="0.4"/>
        <vType id="type4" length="3.5" carFollowModel="IDM"    speedFactor="normc(1,0.1,0.2,2)" lcSpeedGain="0.8" probability="0.4"/>
    </vTypeDistribution>
</routes>
