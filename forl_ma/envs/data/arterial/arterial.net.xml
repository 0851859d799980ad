<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T02:11:18.265261+00:00 by Eclipse SUMO netgenerate 1.28.0
<netgenerateConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netgenerateConfiguration.xsd">

    <grid_network>
        <grid value="true"/>
        <grid.length value="300"/>
        <grid.x-number value="3"/>
        <grid.y-number value="1"/>
        <grid.attach-length value="300"/>
    </grid_network>

    <output>
        <output-file value="/work/main/forl_ma/envs/data/arterial/arterial.net.xml"/>
    </output>

    <processing>
        <turn-lanes value="1"/>
        <turn-lanes.length value="100"/>
    </processing>

    <building_defaults>
        <default.lanenumber value="2"/>
        <default.speed value="13.89"/>
        <default.junctions.type value="traffic_light"/>
    </building_defaults>

    <tls_building>
        <tls.yellow.time value="3"/>
        <tls.left-green.time value="12"/>
        <tls.layout value="opposites"/>
    </tls_building>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

    <report>
        <no-warnings value="true"/>
    </report>

    <random_number>
        <seed value="0"/>
    </random_number>

</netgenerateConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1200.00,600.00" origBoundary="0.00,0.00,1200.00,600.00" projParameter="!"/>

    <edge id=":A0_0" function="internal">
        <lane id=":A0_0_0" index="0" speed="6.51" length="9.03" shape="293.60,312.00 293.25,309.55 292.20,307.80 290.45,306.75 288.00,306.40"/>
    </edge>
    <edge id=":A0_1" function="internal">
        <lane id=":A0_1_0" index="0" speed="13.89" length="24.00" shape="293.60,312.00 293.60,288.00"/>
        <lane id=":A0_1_1" index="1" speed="13.89" length="24.00" shape="296.80,312.00 296.80,288.00"/>
    </edge>
    <edge id=":A0_3" function="internal">
        <lane id=":A0_3_0" index="0" speed="9.84" length="6.30" shape="300.00,312.00 300.71,305.74"/>
    </edge>
    <edge id=":A0_16" function="internal">
        <lane id=":A0_16_0" index="0" speed="9.84" length="15.70" shape="300.71,305.74 300.75,305.35 303.00,300.60 306.75,297.75 312.00,296.80"/>
    </edge>
    <edge id=":A0_4" function="internal">
        <lane id=":A0_4_0" index="0" speed="6.51" length="9.03" shape="312.00,306.40 309.55,306.75 307.80,307.80 306.75,309.55 306.40,312.00"/>
    </edge>
    <edge id=":A0_5" function="internal">
        <lane id=":A0_5_0" index="0" speed="13.89" length="24.00" shape="312.00,306.40 288.00,306.40"/>
        <lane id=":A0_5_1" index="1" speed="13.89" length="24.00" shape="312.00,303.20 288.00,303.20"/>
    </edge>
    <edge id=":A0_7" function="internal">
        <lane id=":A0_7_0" index="0" speed="9.84" length="6.30" shape="312.00,300.00 305.74,299.29"/>
    </edge>
    <edge id=":A0_17" function="internal">
        <lane id=":A0_17_0" index="0" speed="9.84" length="15.70" shape="305.74,299.29 305.35,299.25 300.60,297.00 297.75,293.25 296.80,288.00"/>
    </edge>
    <edge id=":A0_8" function="internal">
        <lane id=":A0_8_0" index="0" speed="6.51" length="9.03" shape="306.40,288.00 306.75,290.45 307.80,292.20 309.55,293.25 312.00,293.60"/>
    </edge>
    <edge id=":A0_9" function="internal">
        <lane id=":A0_9_0" index="0" speed="13.89" length="24.00" shape="306.40,288.00 306.40,312.00"/>
        <lane id=":A0_9_1" index="1" speed="13.89" length="24.00" shape="303.20,288.00 303.20,312.00"/>
    </edge>
    <edge id=":A0_11" function="internal">
        <lane id=":A0_11_0" index="0" speed="9.84" length="6.30" shape="300.00,288.00 299.29,294.26"/>
    </edge>
    <edge id=":A0_18" function="internal">
        <lane id=":A0_18_0" index="0" speed="9.84" length="15.70" shape="299.29,294.26 299.25,294.65 297.00,299.40 293.25,302.25 288.00,303.20"/>
    </edge>
    <edge id=":A0_12" function="internal">
        <lane id=":A0_12_0" index="0" speed="6.51" length="9.03" shape="288.00,293.60 290.45,293.25 292.20,292.20 293.25,290.45 293.60,288.00"/>
    </edge>
    <edge id=":A0_13" function="internal">
        <lane id=":A0_13_0" index="0" speed="13.89" length="24.00" shape="288.00,293.60 312.00,293.60"/>
        <lane id=":A0_13_1" index="1" speed="13.89" length="24.00" shape="288.00,296.80 312.00,296.80"/>
    </edge>
    <edge id=":A0_15" function="internal">
        <lane id=":A0_15_0" index="0" speed="9.84" length="6.30" shape="288.00,300.00 294.26,300.71"/>
    </edge>
    <edge id=":A0_19" function="internal">
        <lane id=":A0_19_0" index="0" speed="9.84" length="15.70" shape="294.26,300.71 294.65,300.75 299.40,303.00 302.25,306.75 303.20,312.00"/>
    </edge>
    <edge id=":A0B0.200.00_0" function="internal">
        <lane id=":A0B0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="496.00,293.60 504.00,293.60"/>
        <lane id=":A0B0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="496.00,296.80 504.00,296.80"/>
        <lane id=":A0B0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="496.00,296.80 498.46,297.30 500.00,298.40 501.54,299.50 504.00,300.00"/>
    </edge>
    <edge id=":B0_0" function="internal">
        <lane id=":B0_0_0" index="0" speed="6.51" length="9.03" shape="593.60,312.00 593.25,309.55 592.20,307.80 590.45,306.75 588.00,306.40"/>
    </edge>
    <edge id=":B0_1" function="internal">
        <lane id=":B0_1_0" index="0" speed="13.89" length="24.00" shape="593.60,312.00 593.60,288.00"/>
        <lane id=":B0_1_1" index="1" speed="13.89" length="24.00" shape="596.80,312.00 596.80,288.00"/>
    </edge>
    <edge id=":B0_3" function="internal">
        <lane id=":B0_3_0" index="0" speed="9.84" length="6.30" shape="600.00,312.00 600.71,305.74"/>
    </edge>
    <edge id=":B0_16" function="internal">
        <lane id=":B0_16_0" index="0" speed="9.84" length="15.70" shape="600.71,305.74 600.75,305.35 603.00,300.60 606.75,297.75 612.00,296.80"/>
    </edge>
    <edge id=":B0_4" function="internal">
        <lane id=":B0_4_0" index="0" speed="6.51" length="9.03" shape="612.00,306.40 609.55,306.75 607.80,307.80 606.75,309.55 606.40,312.00"/>
    </edge>
    <edge id=":B0_5" function="internal">
        <lane id=":B0_5_0" index="0" speed="13.89" length="24.00" shape="612.00,306.40 588.00,306.40"/>
        <lane id=":B0_5_1" index="1" speed="13.89" length="24.00" shape="612.00,303.20 588.00,303.20"/>
    </edge>
    <edge id=":B0_7" function="internal">
        <lane id=":B0_7_0" index="0" speed="9.84" length="6.30" shape="612.00,300.00 605.74,299.29"/>
    </edge>
    <edge id=":B0_17" function="internal">
        <lane id=":B0_17_0" index="0" speed="9.84" length="15.70" shape="605.74,299.29 605.35,299.25 600.60,297.00 597.75,293.25 596.80,288.00"/>
    </edge>
    <edge id=":B0_8" function="internal">
        <lane id=":B0_8_0" index="0" speed="6.51" length="9.03" shape="606.40,288.00 606.75,290.45 607.80,292.20 609.55,293.25 612.00,293.60"/>
    </edge>
    <edge id=":B0_9" function="internal">
        <lane id=":B0_9_0" index="0" speed="13.89" length="24.00" shape="606.40,288.00 606.40,312.00"/>
        <lane id=":B0_9_1" index="1" speed="13.89" length="24.00" shape="603.20,288.00 603.20,312.00"/>
    </edge>
    <edge id=":B0_11" function="internal">
        <lane id=":B0_11_0" index="0" speed="9.84" length="6.30" shape="600.00,288.00 599.29,294.26"/>
    </edge>
    <edge id=":B0_18" function="internal">
        <lane id=":B0_18_0" index="0" speed="9.84" length="15.70" shape="599.29,294.26 599.25,294.65 597.00,299.40 593.25,302.25 588.00,303.20"/>
    </edge>
    <edge id=":B0_12" function="internal">
        <lane id=":B0_12_0" index="0" speed="6.51" length="9.03" shape="588.00,293.60 590.45,293.25 592.20,292.20 593.25,290.45 593.60,288.00"/>
    </edge>
    <edge id=":B0_13" function="internal">
        <lane id=":B0_13_0" index="0" speed="13.89" length="24.00" shape="588.00,293.60 612.00,293.60"/>
        <lane id=":B0_13_1" index="1" speed="13.89" length="24.00" shape="588.00,296.80 612.00,296.80"/>
    </edge>
    <edge id=":B0_15" function="internal">
        <lane id=":B0_15_0" index="0" speed="9.84" length="6.30" shape="588.00,300.00 594.26,300.71"/>
    </edge>
    <edge id=":B0_19" function="internal">
        <lane id=":B0_19_0" index="0" speed="9.84" length="15.70" shape="594.26,300.71 594.65,300.75 599.40,303.00 602.25,306.75 603.20,312.00"/>
    </edge>
    <edge id=":B0A0.200.00_0" function="internal">
        <lane id=":B0A0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="404.00,306.40 396.00,306.40"/>
        <lane id=":B0A0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="404.00,303.20 396.00,303.20"/>
        <lane id=":B0A0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="404.00,303.20 401.54,302.70 400.00,301.60 398.46,300.50 396.00,300.00"/>
    </edge>
    <edge id=":B0C0.200.00_0" function="internal">
        <lane id=":B0C0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="796.00,293.60 804.00,293.60"/>
        <lane id=":B0C0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="796.00,296.80 804.00,296.80"/>
        <lane id=":B0C0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="796.00,296.80 798.46,297.30 800.00,298.40 801.54,299.50 804.00,300.00"/>
    </edge>
    <edge id=":C0_0" function="internal">
        <lane id=":C0_0_0" index="0" speed="6.51" length="9.03" shape="893.60,312.00 893.25,309.55 892.20,307.80 890.45,306.75 888.00,306.40"/>
    </edge>
    <edge id=":C0_1" function="internal">
        <lane id=":C0_1_0" index="0" speed="13.89" length="24.00" shape="893.60,312.00 893.60,288.00"/>
        <lane id=":C0_1_1" index="1" speed="13.89" length="24.00" shape="896.80,312.00 896.80,288.00"/>
    </edge>
    <edge id=":C0_3" function="internal">
        <lane id=":C0_3_0" index="0" speed="9.84" length="6.30" shape="900.00,312.00 900.71,305.74"/>
    </edge>
    <edge id=":C0_16" function="internal">
        <lane id=":C0_16_0" index="0" speed="9.84" length="15.70" shape="900.71,305.74 900.75,305.35 903.00,300.60 906.75,297.75 912.00,296.80"/>
    </edge>
    <edge id=":C0_4" function="internal">
        <lane id=":C0_4_0" index="0" speed="6.51" length="9.03" shape="912.00,306.40 909.55,306.75 907.80,307.80 906.75,309.55 906.40,312.00"/>
    </edge>
    <edge id=":C0_5" function="internal">
        <lane id=":C0_5_0" index="0" speed="13.89" length="24.00" shape="912.00,306.40 888.00,306.40"/>
        <lane id=":C0_5_1" index="1" speed="13.89" length="24.00" shape="912.00,303.20 888.00,303.20"/>
    </edge>
    <edge id=":C0_7" function="internal">
        <lane id=":C0_7_0" index="0" speed="9.84" length="6.30" shape="912.00,300.00 905.74,299.29"/>
    </edge>
    <edge id=":C0_17" function="internal">
        <lane id=":C0_17_0" index="0" speed="9.84" length="15.70" shape="905.74,299.29 905.35,299.25 900.60,297.00 897.75,293.25 896.80,288.00"/>
    </edge>
    <edge id=":C0_8" function="internal">
        <lane id=":C0_8_0" index="0" speed="6.51" length="9.03" shape="906.40,288.00 906.75,290.45 907.80,292.20 909.55,293.25 912.00,293.60"/>
    </edge>
    <edge id=":C0_9" function="internal">
        <lane id=":C0_9_0" index="0" speed="13.89" length="24.00" shape="906.40,288.00 906.40,312.00"/>
        <lane id=":C0_9_1" index="1" speed="13.89" length="24.00" shape="903.20,288.00 903.20,312.00"/>
    </edge>
    <edge id=":C0_11" function="internal">
        <lane id=":C0_11_0" index="0" speed="9.84" length="6.30" shape="900.00,288.00 899.29,294.26"/>
    </edge>
    <edge id=":C0_18" function="internal">
        <lane id=":C0_18_0" index="0" speed="9.84" length="15.70" shape="899.29,294.26 899.25,294.65 897.00,299.40 893.25,302.25 888.00,303.20"/>
    </edge>
    <edge id=":C0_12" function="internal">
        <lane id=":C0_12_0" index="0" speed="6.51" length="9.03" shape="888.00,293.60 890.45,293.25 892.20,292.20 893.25,290.45 893.60,288.00"/>
    </edge>
    <edge id=":C0_13" function="internal">
        <lane id=":C0_13_0" index="0" speed="13.89" length="24.00" shape="888.00,293.60 912.00,293.60"/>
        <lane id=":C0_13_1" index="1" speed="13.89" length="24.00" shape="888.00,296.80 912.00,296.80"/>
    </edge>
    <edge id=":C0_15" function="internal">
        <lane id=":C0_15_0" index="0" speed="9.84" length="6.30" shape="888.00,300.00 894.26,300.71"/>
    </edge>
    <edge id=":C0_19" function="internal">
        <lane id=":C0_19_0" index="0" speed="9.84" length="15.70" shape="894.26,300.71 894.65,300.75 899.40,303.00 902.25,306.75 903.20,312.00"/>
    </edge>
    <edge id=":C0B0.200.00_0" function="internal">
        <lane id=":C0B0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="704.00,306.40 696.00,306.40"/>
        <lane id=":C0B0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="704.00,303.20 696.00,303.20"/>
        <lane id=":C0B0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="704.00,303.20 701.54,302.70 700.00,301.60 698.46,300.50 696.00,300.00"/>
    </edge>
    <edge id=":bottom0A0.200.00_0" function="internal">
        <lane id=":bottom0A0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="306.40,196.00 306.40,204.00"/>
        <lane id=":bottom0A0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="303.20,196.00 303.20,204.00"/>
        <lane id=":bottom0A0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="303.20,196.00 302.70,198.46 301.60,200.00 300.50,201.54 300.00,204.00"/>
    </edge>
    <edge id=":bottom1B0.200.00_0" function="internal">
        <lane id=":bottom1B0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="606.40,196.00 606.40,204.00"/>
        <lane id=":bottom1B0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="603.20,196.00 603.20,204.00"/>
        <lane id=":bottom1B0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="603.20,196.00 602.70,198.46 601.60,200.00 600.50,201.54 600.00,204.00"/>
    </edge>
    <edge id=":bottom2C0.200.00_0" function="internal">
        <lane id=":bottom2C0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="906.40,196.00 906.40,204.00"/>
        <lane id=":bottom2C0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="903.20,196.00 903.20,204.00"/>
        <lane id=":bottom2C0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="903.20,196.00 902.70,198.46 901.60,200.00 900.50,201.54 900.00,204.00"/>
    </edge>
    <edge id=":left0A0.200.00_0" function="internal">
        <lane id=":left0A0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="196.00,293.60 204.00,293.60"/>
        <lane id=":left0A0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="196.00,296.80 204.00,296.80"/>
        <lane id=":left0A0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="196.00,296.80 198.46,297.30 200.00,298.40 201.54,299.50 204.00,300.00"/>
    </edge>
    <edge id=":right0C0.200.00_0" function="internal">
        <lane id=":right0C0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="1004.00,306.40 996.00,306.40"/>
        <lane id=":right0C0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="1004.00,303.20 996.00,303.20"/>
        <lane id=":right0C0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="1004.00,303.20 1001.54,302.70 1000.00,301.60 998.46,300.50 996.00,300.00"/>
    </edge>
    <edge id=":top0A0.200.00_0" function="internal">
        <lane id=":top0A0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="293.60,404.00 293.60,396.00"/>
        <lane id=":top0A0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="296.80,404.00 296.80,396.00"/>
        <lane id=":top0A0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="296.80,404.00 297.30,401.54 298.40,400.00 299.50,398.46 300.00,396.00"/>
    </edge>
    <edge id=":top1B0.200.00_0" function="internal">
        <lane id=":top1B0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="593.60,404.00 593.60,396.00"/>
        <lane id=":top1B0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="596.80,404.00 596.80,396.00"/>
        <lane id=":top1B0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="596.80,404.00 597.30,401.54 598.40,400.00 599.50,398.46 600.00,396.00"/>
    </edge>
    <edge id=":top2C0.200.00_0" function="internal">
        <lane id=":top2C0.200.00_0_0" index="0" speed="13.89" length="8.27" shape="893.60,404.00 893.60,396.00"/>
        <lane id=":top2C0.200.00_0_1" index="1" speed="13.89" length="8.27" shape="896.80,404.00 896.80,396.00"/>
        <lane id=":top2C0.200.00_0_2" index="2" speed="13.89" length="8.27" shape="896.80,404.00 897.30,401.54 898.40,400.00 899.50,398.46 900.00,396.00"/>
    </edge>

    <edge id="A0B0" from="A0" to="A0B0.200.00" priority="-1" shape="300.00,298.40 500.00,298.40">
        <lane id="A0B0_0" index="0" speed="13.89" length="184.00" shape="312.00,293.60 496.00,293.60"/>
        <lane id="A0B0_1" index="1" speed="13.89" length="184.00" shape="312.00,296.80 496.00,296.80"/>
    </edge>
    <edge id="A0B0.200.00" from="A0B0.200.00" to="B0" priority="-1" shape="500.00,301.60 600.00,301.60">
        <lane id="A0B0.200.00_0" index="0" speed="13.89" length="84.00" shape="504.00,293.60 588.00,293.60"/>
        <lane id="A0B0.200.00_1" index="1" speed="13.89" length="84.00" shape="504.00,296.80 588.00,296.80"/>
        <lane id="A0B0.200.00_2" index="2" speed="13.89" length="84.00" shape="504.00,300.00 588.00,300.00"/>
    </edge>
    <edge id="A0bottom0" from="A0" to="bottom0" priority="-1" shape="298.40,300.00 298.40,0.00">
        <lane id="A0bottom0_0" index="0" speed="13.89" length="288.00" shape="293.60,288.00 293.60,0.00"/>
        <lane id="A0bottom0_1" index="1" speed="13.89" length="288.00" shape="296.80,288.00 296.80,0.00"/>
    </edge>
    <edge id="A0left0" from="A0" to="left0" priority="-1" shape="300.00,301.60 0.00,301.60">
        <lane id="A0left0_0" index="0" speed="13.89" length="288.00" shape="288.00,306.40 0.00,306.40"/>
        <lane id="A0left0_1" index="1" speed="13.89" length="288.00" shape="288.00,303.20 0.00,303.20"/>
    </edge>
    <edge id="A0top0" from="A0" to="top0" priority="-1" shape="301.60,300.00 301.60,600.00">
        <lane id="A0top0_0" index="0" speed="13.89" length="288.00" shape="306.40,312.00 306.40,600.00"/>
        <lane id="A0top0_1" index="1" speed="13.89" length="288.00" shape="303.20,312.00 303.20,600.00"/>
    </edge>
    <edge id="B0A0" from="B0" to="B0A0.200.00" priority="-1" shape="600.00,301.60 400.00,301.60">
        <lane id="B0A0_0" index="0" speed="13.89" length="184.00" shape="588.00,306.40 404.00,306.40"/>
        <lane id="B0A0_1" index="1" speed="13.89" length="184.00" shape="588.00,303.20 404.00,303.20"/>
    </edge>
    <edge id="B0A0.200.00" from="B0A0.200.00" to="A0" priority="-1" shape="400.00,298.40 300.00,298.40">
        <lane id="B0A0.200.00_0" index="0" speed="13.89" length="84.00" shape="396.00,306.40 312.00,306.40"/>
        <lane id="B0A0.200.00_1" index="1" speed="13.89" length="84.00" shape="396.00,303.20 312.00,303.20"/>
        <lane id="B0A0.200.00_2" index="2" speed="13.89" length="84.00" shape="396.00,300.00 312.00,300.00"/>
    </edge>
    <edge id="B0C0" from="B0" to="B0C0.200.00" priority="-1" shape="600.00,298.40 800.00,298.40">
        <lane id="B0C0_0" index="0" speed="13.89" length="184.00" shape="612.00,293.60 796.00,293.60"/>
        <lane id="B0C0_1" index="1" speed="13.89" length="184.00" shape="612.00,296.80 796.00,296.80"/>
    </edge>
    <edge id="B0C0.200.00" from="B0C0.200.00" to="C0" priority="-1" shape="800.00,301.60 900.00,301.60">
        <lane id="B0C0.200.00_0" index="0" speed="13.89" length="84.00" shape="804.00,293.60 888.00,293.60"/>
        <lane id="B0C0.200.00_1" index="1" speed="13.89" length="84.00" shape="804.00,296.80 888.00,296.80"/>
        <lane id="B0C0.200.00_2" index="2" speed="13.89" length="84.00" shape="804.00,300.00 888.00,300.00"/>
    </edge>
    <edge id="B0bottom1" from="B0" to="bottom1" priority="-1" shape="598.40,300.00 598.40,0.00">
        <lane id="B0bottom1_0" index="0" speed="13.89" length="288.00" shape="593.60,288.00 593.60,0.00"/>
        <lane id="B0bottom1_1" index="1" speed="13.89" length="288.00" shape="596.80,288.00 596.80,0.00"/>
    </edge>
    <edge id="B0top1" from="B0" to="top1" priority="-1" shape="601.60,300.00 601.60,600.00">
        <lane id="B0top1_0" index="0" speed="13.89" length="288.00" shape="606.40,312.00 606.40,600.00"/>
        <lane id="B0top1_1" index="1" speed="13.89" length="288.00" shape="603.20,312.00 603.20,600.00"/>
    </edge>
    <edge id="C0B0" from="C0" to="C0B0.200.00" priority="-1" shape="900.00,301.60 700.00,301.60">
        <lane id="C0B0_0" index="0" speed="13.89" length="184.00" shape="888.00,306.40 704.00,306.40"/>
        <lane id="C0B0_1" index="1" speed="13.89" length="184.00" shape="888.00,303.20 704.00,303.20"/>
    </edge>
    <edge id="C0B0.200.00" from="C0B0.200.00" to="B0" priority="-1" shape="700.00,298.40 600.00,298.40">
        <lane id="C0B0.200.00_0" index="0" speed="13.89" length="84.00" shape="696.00,306.40 612.00,306.40"/>
        <lane id="C0B0.200.00_1" index="1" speed="13.89" length="84.00" shape="696.00,303.20 612.00,303.20"/>
        <lane id="C0B0.200.00_2" index="2" speed="13.89" length="84.00" shape="696.00,300.00 612.00,300.00"/>
    </edge>
    <edge id="C0bottom2" from="C0" to="bottom2" priority="-1" shape="898.40,300.00 898.40,0.00">
        <lane id="C0bottom2_0" index="0" speed="13.89" length="288.00" shape="893.60,288.00 893.60,0.00"/>
        <lane id="C0bottom2_1" index="1" speed="13.89" length="288.00" shape="896.80,288.00 896.80,0.00"/>
    </edge>
    <edge id="C0right0" from="C0" to="right0" priority="-1" shape="900.00,298.40 1200.00,298.40">
        <lane id="C0right0_0" index="0" speed="13.89" length="288.00" shape="912.00,293.60 1200.00,293.60"/>
        <lane id="C0right0_1" index="1" speed="13.89" length="288.00" shape="912.00,296.80 1200.00,296.80"/>
    </edge>
    <edge id="C0top2" from="C0" to="top2" priority="-1" shape="901.60,300.00 901.60,600.00">
        <lane id="C0top2_0" index="0" speed="13.89" length="288.00" shape="906.40,312.00 906.40,600.00"/>
        <lane id="C0top2_1" index="1" speed="13.89" length="288.00" shape="903.20,312.00 903.20,600.00"/>
    </edge>
    <edge id="bottom0A0" from="bottom0" to="bottom0A0.200.00" priority="-1" shape="301.60,0.00 301.60,200.00">
        <lane id="bottom0A0_0" index="0" speed="13.89" length="196.00" shape="306.40,0.00 306.40,196.00"/>
        <lane id="bottom0A0_1" index="1" speed="13.89" length="196.00" shape="303.20,0.00 303.20,196.00"/>
    </edge>
    <edge id="bottom0A0.200.00" from="bottom0A0.200.00" to="A0" priority="-1" shape="298.40,200.00 298.40,300.00">
        <lane id="bottom0A0.200.00_0" index="0" speed="13.89" length="84.00" shape="306.40,204.00 306.40,288.00"/>
        <lane id="bottom0A0.200.00_1" index="1" speed="13.89" length="84.00" shape="303.20,204.00 303.20,288.00"/>
        <lane id="bottom0A0.200.00_2" index="2" speed="13.89" length="84.00" shape="300.00,204.00 300.00,288.00"/>
    </edge>
    <edge id="bottom1B0" from="bottom1" to="bottom1B0.200.00" priority="-1" shape="601.60,0.00 601.60,200.00">
        <lane id="bottom1B0_0" index="0" speed="13.89" length="196.00" shape="606.40,0.00 606.40,196.00"/>
        <lane id="bottom1B0_1" index="1" speed="13.89" length="196.00" shape="603.20,0.00 603.20,196.00"/>
    </edge>
    <edge id="bottom1B0.200.00" from="bottom1B0.200.00" to="B0" priority="-1" shape="598.40,200.00 598.40,300.00">
        <lane id="bottom1B0.200.00_0" index="0" speed="13.89" length="84.00" shape="606.40,204.00 606.40,288.00"/>
        <lane id="bottom1B0.200.00_1" index="1" speed="13.89" length="84.00" shape="603.20,204.00 603.20,288.00"/>
        <lane id="bottom1B0.200.00_2" index="2" speed="13.89" length="84.00" shape="600.00,204.00 600.00,288.00"/>
    </edge>
    <edge id="bottom2C0" from="bottom2" to="bottom2C0.200.00" priority="-1" shape="901.60,0.00 901.60,200.00">
        <lane id="bottom2C0_0" index="0" speed="13.89" length="196.00" shape="906.40,0.00 906.40,196.00"/>
        <lane id="bottom2C0_1" index="1" speed="13.89" length="196.00" shape="903.20,0.00 903.20,196.00"/>
    </edge>
    <edge id="bottom2C0.200.00" from="bottom2C0.200.00" to="C0" priority="-1" shape="898.40,200.00 898.40,300.00">
        <lane id="bottom2C0.200.00_0" index="0" speed="13.89" length="84.00" shape="906.40,204.00 906.40,288.00"/>
        <lane id="bottom2C0.200.00_1" index="1" speed="13.89" length="84.00" shape="903.20,204.00 903.20,288.00"/>
        <lane id="bottom2C0.200.00_2" index="2" speed="13.89" length="84.00" shape="900.00,204.00 900.00,288.00"/>
    </edge>
    <edge id="left0A0" from="left0" to="left0A0.200.00" priority="-1" shape="0.00,298.40 200.00,298.40">
        <lane id="left0A0_0" index="0" speed="13.89" length="196.00" shape="0.00,293.60 196.00,293.60"/>
        <lane id="left0A0_1" index="1" speed="13.89" length="196.00" shape="0.00,296.80 196.00,296.80"/>
    </edge>
    <edge id="left0A0.200.00" from="left0A0.200.00" to="A0" priority="-1" shape="200.00,301.60 300.00,301.60">
        <lane id="left0A0.200.00_0" index="0" speed="13.89" length="84.00" shape="204.00,293.60 288.00,293.60"/>
        <lane id="left0A0.200.00_1" index="1" speed="13.89" length="84.00" shape="204.00,296.80 288.00,296.80"/>
        <lane id="left0A0.200.00_2" index="2" speed="13.89" length="84.00" shape="204.00,300.00 288.00,300.00"/>
    </edge>
    <edge id="right0C0" from="right0" to="right0C0.200.00" priority="-1" shape="1200.00,301.60 1000.00,301.60">
        <lane id="right0C0_0" index="0" speed="13.89" length="196.00" shape="1200.00,306.40 1004.00,306.40"/>
        <lane id="right0C0_1" index="1" speed="13.89" length="196.00" shape="1200.00,303.20 1004.00,303.20"/>
    </edge>
    <edge id="right0C0.200.00" from="right0C0.200.00" to="C0" priority="-1" shape="1000.00,298.40 900.00,298.40">
        <lane id="right0C0.200.00_0" index="0" speed="13.89" length="84.00" shape="996.00,306.40 912.00,306.40"/>
        <lane id="right0C0.200.00_1" index="1" speed="13.89" length="84.00" shape="996.00,303.20 912.00,303.20"/>
        <lane id="right0C0.200.00_2" index="2" speed="13.89" length="84.00" shape="996.00,300.00 912.00,300.00"/>
    </edge>
    <edge id="top0A0" from="top0" to="top0A0.200.00" priority="-1" shape="298.40,600.00 298.40,400.00">
        <lane id="top0A0_0" index="0" speed="13.89" length="196.00" shape="293.60,600.00 293.60,404.00"/>
        <lane id="top0A0_1" index="1" speed="13.89" length="196.00" shape="296.80,600.00 296.80,404.00"/>
    </edge>
    <edge id="top0A0.200.00" from="top0A0.200.00" to="A0" priority="-1" shape="301.60,400.00 301.60,300.00">
        <lane id="top0A0.200.00_0" index="0" speed="13.89" length="84.00" shape="293.60,396.00 293.60,312.00"/>
        <lane id="top0A0.200.00_1" index="1" speed="13.89" length="84.00" shape="296.80,396.00 296.80,312.00"/>
        <lane id="top0A0.200.00_2" index="2" speed="13.89" length="84.00" shape="300.00,396.00 300.00,312.00"/>
    </edge>
    <edge id="top1B0" from="top1" to="top1B0.200.00" priority="-1" shape="598.40,600.00 598.40,400.00">
        <lane id="top1B0_0" index="0" speed="13.89" length="196.00" shape="593.60,600.00 593.60,404.00"/>
        <lane id="top1B0_1" index="1" speed="13.89" length="196.00" shape="596.80,600.00 596.80,404.00"/>
    </edge>
    <edge id="top1B0.200.00" from="top1B0.200.00" to="B0" priority="-1" shape="601.60,400.00 601.60,300.00">
        <lane id="top1B0.200.00_0" index="0" speed="13.89" length="84.00" shape="593.60,396.00 593.60,312.00"/>
        <lane id="top1B0.200.00_1" index="1" speed="13.89" length="84.00" shape="596.80,396.00 596.80,312.00"/>
        <lane id="top1B0.200.00_2" index="2" speed="13.89" length="84.00" shape="600.00,396.00 600.00,312.00"/>
    </edge>
    <edge id="top2C0" from="top2" to="top2C0.200.00" priority="-1" shape="898.40,600.00 898.40,400.00">
        <lane id="top2C0_0" index="0" speed="13.89" length="196.00" shape="893.60,600.00 893.60,404.00"/>
        <lane id="top2C0_1" index="1" speed="13.89" length="196.00" shape="896.80,600.00 896.80,404.00"/>
    </edge>
    <edge id="top2C0.200.00" from="top2C0.200.00" to="C0" priority="-1" shape="901.60,400.00 901.60,300.00">
        <lane id="top2C0.200.00_0" index="0" speed="13.89" length="84.00" shape="893.60,396.00 893.60,312.00"/>
        <lane id="top2C0.200.00_1" index="1" speed="13.89" length="84.00" shape="896.80,396.00 896.80,312.00"/>
        <lane id="top2C0.200.00_2" index="2" speed="13.89" length="84.00" shape="900.00,396.00 900.00,312.00"/>
    </edge>

    <tlLogic id="A0" type="static" programID="0" offset="0">
        <phase duration="27" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyygrrrryyygrrrr"/>
        <phase duration="12" state="rrrGrrrrrrrGrrrr"/>
        <phase duration="3"  state="rrryrrrrrrryrrrr"/>
        <phase duration="27" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyygrrrryyyg"/>
        <phase duration="12" state="rrrrrrrGrrrrrrrG"/>
        <phase duration="3"  state="rrrrrrryrrrrrrry"/>
    </tlLogic>
    <tlLogic id="B0" type="static" programID="0" offset="0">
        <phase duration="27" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyygrrrryyygrrrr"/>
        <phase duration="12" state="rrrGrrrrrrrGrrrr"/>
        <phase duration="3"  state="rrryrrrrrrryrrrr"/>
        <phase duration="27" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyygrrrryyyg"/>
        <phase duration="12" state="rrrrrrrGrrrrrrrG"/>
        <phase duration="3"  state="rrrrrrryrrrrrrry"/>
    </tlLogic>
    <tlLogic id="C0" type="static" programID="0" offset="0">
        <phase duration="27" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyygrrrryyygrrrr"/>
        <phase duration="12" state="rrrGrrrrrrrGrrrr"/>
        <phase duration="3"  state="rrryrrrrrrryrrrr"/>
        <phase duration="27" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyygrrrryyyg"/>
        <phase duration="12" state="rrrrrrrGrrrrrrrG"/>
        <phase duration="3"  state="rrrrrrryrrrrrrry"/>
    </tlLogic>

    <junction id="A0" type="traffic_light" x="300.00" y="300.00" incLanes="top0A0.200.00_0 top0A0.200.00_1 top0A0.200.00_2 B0A0.200.00_0 B0A0.200.00_1 B0A0.200.00_2 bottom0A0.200.00_0 bottom0A0.200.00_1 bottom0A0.200.00_2 left0A0.200.00_0 left0A0.200.00_1 left0A0.200.00_2" intLanes=":A0_0_0 :A0_1_0 :A0_1_1 :A0_16_0 :A0_4_0 :A0_5_0 :A0_5_1 :A0_17_0 :A0_8_0 :A0_9_0 :A0_9_1 :A0_18_0 :A0_12_0 :A0_13_0 :A0_13_1 :A0_19_0" shape="292.00,312.00 308.00,312.00 308.44,309.78 309.00,309.00 309.78,308.44 310.78,308.11 312.00,308.00 312.00,292.00 309.78,291.56 309.00,291.00 308.44,290.22 308.11,289.22 308.00,288.00 292.00,288.00 291.56,290.22 291.00,291.00 290.22,291.56 289.22,291.89 288.00,292.00 288.00,308.00 290.22,308.44 291.00,309.00 291.56,309.78 291.89,310.78">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="A0B0.200.00" type="priority" x="500.00" y="300.00" incLanes="A0B0_0 A0B0_1" intLanes=":A0B0.200.00_0_0 :A0B0.200.00_0_1 :A0B0.200.00_0_2" shape="504.00,301.60 504.00,292.00 496.00,292.00 496.00,298.40 499.03,299.23 500.97,300.77 502.21,301.36">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="B0" type="traffic_light" x="600.00" y="300.00" incLanes="top1B0.200.00_0 top1B0.200.00_1 top1B0.200.00_2 C0B0.200.00_0 C0B0.200.00_1 C0B0.200.00_2 bottom1B0.200.00_0 bottom1B0.200.00_1 bottom1B0.200.00_2 A0B0.200.00_0 A0B0.200.00_1 A0B0.200.00_2" intLanes=":B0_0_0 :B0_1_0 :B0_1_1 :B0_16_0 :B0_4_0 :B0_5_0 :B0_5_1 :B0_17_0 :B0_8_0 :B0_9_0 :B0_9_1 :B0_18_0 :B0_12_0 :B0_13_0 :B0_13_1 :B0_19_0" shape="592.00,312.00 608.00,312.00 608.44,309.78 609.00,309.00 609.78,308.44 610.78,308.11 612.00,308.00 612.00,292.00 609.78,291.56 609.00,291.00 608.44,290.22 608.11,289.22 608.00,288.00 592.00,288.00 591.56,290.22 591.00,291.00 590.22,291.56 589.22,291.89 588.00,292.00 588.00,308.00 590.22,308.44 591.00,309.00 591.56,309.78 591.89,310.78">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="B0A0.200.00" type="priority" x="400.00" y="300.00" incLanes="B0A0_0 B0A0_1" intLanes=":B0A0.200.00_0_0 :B0A0.200.00_0_1 :B0A0.200.00_0_2" shape="404.00,308.00 404.00,301.60 400.97,300.77 399.03,299.23 397.79,298.64 396.00,298.40 396.00,308.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="B0C0.200.00" type="priority" x="800.00" y="300.00" incLanes="B0C0_0 B0C0_1" intLanes=":B0C0.200.00_0_0 :B0C0.200.00_0_1 :B0C0.200.00_0_2" shape="804.00,301.60 804.00,292.00 796.00,292.00 796.00,298.40 799.03,299.23 800.97,300.77 802.21,301.36">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="C0" type="traffic_light" x="900.00" y="300.00" incLanes="top2C0.200.00_0 top2C0.200.00_1 top2C0.200.00_2 right0C0.200.00_0 right0C0.200.00_1 right0C0.200.00_2 bottom2C0.200.00_0 bottom2C0.200.00_1 bottom2C0.200.00_2 B0C0.200.00_0 B0C0.200.00_1 B0C0.200.00_2" intLanes=":C0_0_0 :C0_1_0 :C0_1_1 :C0_16_0 :C0_4_0 :C0_5_0 :C0_5_1 :C0_17_0 :C0_8_0 :C0_9_0 :C0_9_1 :C0_18_0 :C0_12_0 :C0_13_0 :C0_13_1 :C0_19_0" shape="892.00,312.00 908.00,312.00 908.44,309.78 909.00,309.00 909.78,308.44 910.78,308.11 912.00,308.00 912.00,292.00 909.78,291.56 909.00,291.00 908.44,290.22 908.11,289.22 908.00,288.00 892.00,288.00 891.56,290.22 891.00,291.00 890.22,291.56 889.22,291.89 888.00,292.00 888.00,308.00 890.22,308.44 891.00,309.00 891.56,309.78 891.89,310.78">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="C0B0.200.00" type="priority" x="700.00" y="300.00" incLanes="C0B0_0 C0B0_1" intLanes=":C0B0.200.00_0_0 :C0B0.200.00_0_1 :C0B0.200.00_0_2" shape="704.00,308.00 704.00,301.60 700.97,300.77 699.03,299.23 697.79,298.64 696.00,298.40 696.00,308.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="bottom0" type="dead_end" x="300.00" y="0.00" incLanes="A0bottom0_0 A0bottom0_1" intLanes="" shape="301.60,0.00 292.00,0.00 298.40,0.00" fringe="outer"/>
    <junction id="bottom0A0.200.00" type="priority" x="300.00" y="200.00" incLanes="bottom0A0_0 bottom0A0_1" intLanes=":bottom0A0.200.00_0_0 :bottom0A0.200.00_0_1 :bottom0A0.200.00_0_2" shape="298.40,204.00 308.00,204.00 308.00,196.00 301.60,196.00 300.77,199.03 299.23,200.97 298.64,202.21">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="bottom1" type="dead_end" x="600.00" y="0.00" incLanes="B0bottom1_0 B0bottom1_1" intLanes="" shape="601.60,0.00 592.00,0.00 598.40,0.00" fringe="outer"/>
    <junction id="bottom1B0.200.00" type="priority" x="600.00" y="200.00" incLanes="bottom1B0_0 bottom1B0_1" intLanes=":bottom1B0.200.00_0_0 :bottom1B0.200.00_0_1 :bottom1B0.200.00_0_2" shape="598.40,204.00 608.00,204.00 608.00,196.00 601.60,196.00 600.77,199.03 599.23,200.97 598.64,202.21">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="bottom2" type="dead_end" x="900.00" y="0.00" incLanes="C0bottom2_0 C0bottom2_1" intLanes="" shape="901.60,0.00 892.00,0.00 898.40,0.00" fringe="outer"/>
    <junction id="bottom2C0.200.00" type="priority" x="900.00" y="200.00" incLanes="bottom2C0_0 bottom2C0_1" intLanes=":bottom2C0.200.00_0_0 :bottom2C0.200.00_0_1 :bottom2C0.200.00_0_2" shape="898.40,204.00 908.00,204.00 908.00,196.00 901.60,196.00 900.77,199.03 899.23,200.97 898.64,202.21">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="left0" type="dead_end" x="0.00" y="300.00" incLanes="A0left0_0 A0left0_1" intLanes="" shape="0.00,298.40 0.00,308.00 0.00,301.60" fringe="outer"/>
    <junction id="left0A0.200.00" type="priority" x="200.00" y="300.00" incLanes="left0A0_0 left0A0_1" intLanes=":left0A0.200.00_0_0 :left0A0.200.00_0_1 :left0A0.200.00_0_2" shape="204.00,301.60 204.00,292.00 196.00,292.00 196.00,298.40 199.03,299.23 200.97,300.77 202.21,301.36">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="right0" type="dead_end" x="1200.00" y="300.00" incLanes="C0right0_0 C0right0_1" intLanes="" shape="1200.00,301.60 1200.00,292.00 1200.00,298.40" fringe="outer"/>
    <junction id="right0C0.200.00" type="priority" x="1000.00" y="300.00" incLanes="right0C0_0 right0C0_1" intLanes=":right0C0.200.00_0_0 :right0C0.200.00_0_1 :right0C0.200.00_0_2" shape="1004.00,308.00 1004.00,301.60 1000.97,300.77 999.03,299.23 997.79,298.64 996.00,298.40 996.00,308.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="top0" type="dead_end" x="300.00" y="600.00" incLanes="A0top0_0 A0top0_1" intLanes="" shape="298.40,600.00 308.00,600.00 301.60,600.00" fringe="outer"/>
    <junction id="top0A0.200.00" type="priority" x="300.00" y="400.00" incLanes="top0A0_0 top0A0_1" intLanes=":top0A0.200.00_0_0 :top0A0.200.00_0_1 :top0A0.200.00_0_2" shape="292.00,404.00 298.40,404.00 299.23,400.97 300.77,399.03 301.36,397.79 301.60,396.00 292.00,396.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="top1" type="dead_end" x="600.00" y="600.00" incLanes="B0top1_0 B0top1_1" intLanes="" shape="598.40,600.00 608.00,600.00 601.60,600.00" fringe="outer"/>
    <junction id="top1B0.200.00" type="priority" x="600.00" y="400.00" incLanes="top1B0_0 top1B0_1" intLanes=":top1B0.200.00_0_0 :top1B0.200.00_0_1 :top1B0.200.00_0_2" shape="592.00,404.00 598.40,404.00 599.23,400.97 600.77,399.03 601.36,397.79 601.60,396.00 592.00,396.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="top2" type="dead_end" x="900.00" y="600.00" incLanes="C0top2_0 C0top2_1" intLanes="" shape="898.40,600.00 908.00,600.00 901.60,600.00" fringe="outer"/>
    <junction id="top2C0.200.00" type="priority" x="900.00" y="400.00" incLanes="top2C0_0 top2C0_1" intLanes=":top2C0.200.00_0_0 :top2C0.200.00_0_1 :top2C0.200.00_0_2" shape="892.00,404.00 898.40,404.00 899.23,400.97 900.77,399.03 901.36,397.79 901.60,396.00 892.00,396.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>

    <junction id=":A0_16_0" type="internal" x="300.71" y="305.74" incLanes=":A0_3_0 bottom0A0.200.00_0 bottom0A0.200.00_1" intLanes=":A0_5_0 :A0_5_1 :A0_7_0 :A0_8_0 :A0_9_0 :A0_9_1 :A0_13_0 :A0_13_1 :A0_15_0"/>
    <junction id=":A0_17_0" type="internal" x="305.74" y="299.29" incLanes=":A0_7_0 left0A0.200.00_0 left0A0.200.00_1" intLanes=":A0_1_0 :A0_1_1 :A0_3_0 :A0_9_0 :A0_9_1 :A0_11_0 :A0_12_0 :A0_13_0 :A0_13_1"/>
    <junction id=":A0_18_0" type="internal" x="299.29" y="294.26" incLanes=":A0_11_0 top0A0.200.00_0 top0A0.200.00_1" intLanes=":A0_0_0 :A0_1_0 :A0_1_1 :A0_5_0 :A0_5_1 :A0_7_0 :A0_13_0 :A0_13_1 :A0_15_0"/>
    <junction id=":A0_19_0" type="internal" x="294.26" y="300.71" incLanes=":A0_15_0 B0A0.200.00_0 B0A0.200.00_1" intLanes=":A0_1_0 :A0_1_1 :A0_3_0 :A0_4_0 :A0_5_0 :A0_5_1 :A0_9_0 :A0_9_1 :A0_11_0"/>
    <junction id=":B0_16_0" type="internal" x="600.71" y="305.74" incLanes=":B0_3_0 bottom1B0.200.00_0 bottom1B0.200.00_1" intLanes=":B0_5_0 :B0_5_1 :B0_7_0 :B0_8_0 :B0_9_0 :B0_9_1 :B0_13_0 :B0_13_1 :B0_15_0"/>
    <junction id=":B0_17_0" type="internal" x="605.74" y="299.29" incLanes=":B0_7_0 A0B0.200.00_0 A0B0.200.00_1" intLanes=":B0_1_0 :B0_1_1 :B0_3_0 :B0_9_0 :B0_9_1 :B0_11_0 :B0_12_0 :B0_13_0 :B0_13_1"/>
    <junction id=":B0_18_0" type="internal" x="599.29" y="294.26" incLanes=":B0_11_0 top1B0.200.00_0 top1B0.200.00_1" intLanes=":B0_0_0 :B0_1_0 :B0_1_1 :B0_5_0 :B0_5_1 :B0_7_0 :B0_13_0 :B0_13_1 :B0_15_0"/>
    <junction id=":B0_19_0" type="internal" x="594.26" y="300.71" incLanes=":B0_15_0 C0B0.200.00_0 C0B0.200.00_1" intLanes=":B0_1_0 :B0_1_1 :B0_3_0 :B0_4_0 :B0_5_0 :B0_5_1 :B0_9_0 :B0_9_1 :B0_11_0"/>
    <junction id=":C0_16_0" type="internal" x="900.71" y="305.74" incLanes=":C0_3_0 bottom2C0.200.00_0 bottom2C0.200.00_1" intLanes=":C0_5_0 :C0_5_1 :C0_7_0 :C0_8_0 :C0_9_0 :C0_9_1 :C0_13_0 :C0_13_1 :C0_15_0"/>
    <junction id=":C0_17_0" type="internal" x="905.74" y="299.29" incLanes=":C0_7_0 B0C0.200.00_0 B0C0.200.00_1" intLanes=":C0_1_0 :C0_1_1 :C0_3_0 :C0_9_0 :C0_9_1 :C0_11_0 :C0_12_0 :C0_13_0 :C0_13_1"/>
    <junction id=":C0_18_0" type="internal" x="899.29" y="294.26" incLanes=":C0_11_0 top2C0.200.00_0 top2C0.200.00_1" intLanes=":C0_0_0 :C0_1_0 :C0_1_1 :C0_5_0 :C0_5_1 :C0_7_0 :C0_13_0 :C0_13_1 :C0_15_0"/>
    <junction id=":C0_19_0" type="internal" x="894.26" y="300.71" incLanes=":C0_15_0 right0C0.200.00_0 right0C0.200.00_1" intLanes=":C0_1_0 :C0_1_1 :C0_3_0 :C0_4_0 :C0_5_0 :C0_5_1 :C0_9_0 :C0_9_1 :C0_11_0"/>

    <connection from="A0B0" to="A0B0.200.00" fromLane="0" toLane="0" via=":A0B0.200.00_0_0" dir="s" state="M"/>
    <connection from="A0B0" to="A0B0.200.00" fromLane="1" toLane="1" via=":A0B0.200.00_0_1" dir="s" state="M"/>
    <connection from="A0B0" to="A0B0.200.00" fromLane="1" toLane="2" via=":A0B0.200.00_0_2" dir="s" state="M"/>
    <connection from="A0B0.200.00" to="B0bottom1" fromLane="0" toLane="0" via=":B0_12_0" tl="B0" linkIndex="12" dir="r" state="o"/>
    <connection from="A0B0.200.00" to="B0C0" fromLane="0" toLane="0" via=":B0_13_0" tl="B0" linkIndex="13" dir="s" state="o"/>
    <connection from="A0B0.200.00" to="B0C0" fromLane="1" toLane="1" via=":B0_13_1" tl="B0" linkIndex="14" dir="s" state="o"/>
    <connection from="A0B0.200.00" to="B0top1" fromLane="2" toLane="1" via=":B0_15_0" tl="B0" linkIndex="15" dir="l" state="o"/>
    <connection from="B0A0" to="B0A0.200.00" fromLane="0" toLane="0" via=":B0A0.200.00_0_0" dir="s" state="M"/>
    <connection from="B0A0" to="B0A0.200.00" fromLane="1" toLane="1" via=":B0A0.200.00_0_1" dir="s" state="M"/>
    <connection from="B0A0" to="B0A0.200.00" fromLane="1" toLane="2" via=":B0A0.200.00_0_2" dir="s" state="M"/>
    <connection from="B0A0.200.00" to="A0top0" fromLane="0" toLane="0" via=":A0_4_0" tl="A0" linkIndex="4" dir="r" state="o"/>
    <connection from="B0A0.200.00" to="A0left0" fromLane="0" toLane="0" via=":A0_5_0" tl="A0" linkIndex="5" dir="s" state="o"/>
    <connection from="B0A0.200.00" to="A0left0" fromLane="1" toLane="1" via=":A0_5_1" tl="A0" linkIndex="6" dir="s" state="o"/>
    <connection from="B0A0.200.00" to="A0bottom0" fromLane="2" toLane="1" via=":A0_7_0" tl="A0" linkIndex="7" dir="l" state="o"/>
    <connection from="B0C0" to="B0C0.200.00" fromLane="0" toLane="0" via=":B0C0.200.00_0_0" dir="s" state="M"/>
    <connection from="B0C0" to="B0C0.200.00" fromLane="1" toLane="1" via=":B0C0.200.00_0_1" dir="s" state="M"/>
    <connection from="B0C0" to="B0C0.200.00" fromLane="1" toLane="2" via=":B0C0.200.00_0_2" dir="s" state="M"/>
    <connection from="B0C0.200.00" to="C0bottom2" fromLane="0" toLane="0" via=":C0_12_0" tl="C0" linkIndex="12" dir="r" state="o"/>
    <connection from="B0C0.200.00" to="C0right0" fromLane="0" toLane="0" via=":C0_13_0" tl="C0" linkIndex="13" dir="s" state="o"/>
    <connection from="B0C0.200.00" to="C0right0" fromLane="1" toLane="1" via=":C0_13_1" tl="C0" linkIndex="14" dir="s" state="o"/>
    <connection from="B0C0.200.00" to="C0top2" fromLane="2" toLane="1" via=":C0_15_0" tl="C0" linkIndex="15" dir="l" state="o"/>
    <connection from="C0B0" to="C0B0.200.00" fromLane="0" toLane="0" via=":C0B0.200.00_0_0" dir="s" state="M"/>
    <connection from="C0B0" to="C0B0.200.00" fromLane="1" toLane="1" via=":C0B0.200.00_0_1" dir="s" state="M"/>
    <connection from="C0B0" to="C0B0.200.00" fromLane="1" toLane="2" via=":C0B0.200.00_0_2" dir="s" state="M"/>
    <connection from="C0B0.200.00" to="B0top1" fromLane="0" toLane="0" via=":B0_4_0" tl="B0" linkIndex="4" dir="r" state="o"/>
    <connection from="C0B0.200.00" to="B0A0" fromLane="0" toLane="0" via=":B0_5_0" tl="B0" linkIndex="5" dir="s" state="o"/>
    <connection from="C0B0.200.00" to="B0A0" fromLane="1" toLane="1" via=":B0_5_1" tl="B0" linkIndex="6" dir="s" state="o"/>
    <connection from="C0B0.200.00" to="B0bottom1" fromLane="2" toLane="1" via=":B0_7_0" tl="B0" linkIndex="7" dir="l" state="o"/>
    <connection from="bottom0A0" to="bottom0A0.200.00" fromLane="0" toLane="0" via=":bottom0A0.200.00_0_0" dir="s" state="M"/>
    <connection from="bottom0A0" to="bottom0A0.200.00" fromLane="1" toLane="1" via=":bottom0A0.200.00_0_1" dir="s" state="M"/>
    <connection from="bottom0A0" to="bottom0A0.200.00" fromLane="1" toLane="2" via=":bottom0A0.200.00_0_2" dir="s" state="M"/>
    <connection from="bottom0A0.200.00" to="A0B0" fromLane="0" toLane="0" via=":A0_8_0" tl="A0" linkIndex="8" dir="r" state="O"/>
    <connection from="bottom0A0.200.00" to="A0top0" fromLane="0" toLane="0" via=":A0_9_0" tl="A0" linkIndex="9" dir="s" state="O"/>
    <connection from="bottom0A0.200.00" to="A0top0" fromLane="1" toLane="1" via=":A0_9_1" tl="A0" linkIndex="10" dir="s" state="O"/>
    <connection from="bottom0A0.200.00" to="A0left0" fromLane="2" toLane="1" via=":A0_11_0" tl="A0" linkIndex="11" dir="l" state="o"/>
    <connection from="bottom1B0" to="bottom1B0.200.00" fromLane="0" toLane="0" via=":bottom1B0.200.00_0_0" dir="s" state="M"/>
    <connection from="bottom1B0" to="bottom1B0.200.00" fromLane="1" toLane="1" via=":bottom1B0.200.00_0_1" dir="s" state="M"/>
    <connection from="bottom1B0" to="bottom1B0.200.00" fromLane="1" toLane="2" via=":bottom1B0.200.00_0_2" dir="s" state="M"/>
    <connection from="bottom1B0.200.00" to="B0C0" fromLane="0" toLane="0" via=":B0_8_0" tl="B0" linkIndex="8" dir="r" state="O"/>
    <connection from="bottom1B0.200.00" to="B0top1" fromLane="0" toLane="0" via=":B0_9_0" tl="B0" linkIndex="9" dir="s" state="O"/>
    <connection from="bottom1B0.200.00" to="B0top1" fromLane="1" toLane="1" via=":B0_9_1" tl="B0" linkIndex="10" dir="s" state="O"/>
    <connection from="bottom1B0.200.00" to="B0A0" fromLane="2" toLane="1" via=":B0_11_0" tl="B0" linkIndex="11" dir="l" state="o"/>
    <connection from="bottom2C0" to="bottom2C0.200.00" fromLane="0" toLane="0" via=":bottom2C0.200.00_0_0" dir="s" state="M"/>
    <connection from="bottom2C0" to="bottom2C0.200.00" fromLane="1" toLane="1" via=":bottom2C0.200.00_0_1" dir="s" state="M"/>
    <connection from="bottom2C0" to="bottom2C0.200.00" fromLane="1" toLane="2" via=":bottom2C0.200.00_0_2" dir="s" state="M"/>
    <connection from="bottom2C0.200.00" to="C0right0" fromLane="0" toLane="0" via=":C0_8_0" tl="C0" linkIndex="8" dir="r" state="O"/>
    <connection from="bottom2C0.200.00" to="C0top2" fromLane="0" toLane="0" via=":C0_9_0" tl="C0" linkIndex="9" dir="s" state="O"/>
    <connection from="bottom2C0.200.00" to="C0top2" fromLane="1" toLane="1" via=":C0_9_1" tl="C0" linkIndex="10" dir="s" state="O"/>
    <connection from="bottom2C0.200.00" to="C0B0" fromLane="2" toLane="1" via=":C0_11_0" tl="C0" linkIndex="11" dir="l" state="o"/>
    <connection from="left0A0" to="left0A0.200.00" fromLane="0" toLane="0" via=":left0A0.200.00_0_0" dir="s" state="M"/>
    <connection from="left0A0" to="left0A0.200.00" fromLane="1" toLane="1" via=":left0A0.200.00_0_1" dir="s" state="M"/>
    <connection from="left0A0" to="left0A0.200.00" fromLane="1" toLane="2" via=":left0A0.200.00_0_2" dir="s" state="M"/>
    <connection from="left0A0.200.00" to="A0bottom0" fromLane="0" toLane="0" via=":A0_12_0" tl="A0" linkIndex="12" dir="r" state="o"/>
    <connection from="left0A0.200.00" to="A0B0" fromLane="0" toLane="0" via=":A0_13_0" tl="A0" linkIndex="13" dir="s" state="o"/>
    <connection from="left0A0.200.00" to="A0B0" fromLane="1" toLane="1" via=":A0_13_1" tl="A0" linkIndex="14" dir="s" state="o"/>
    <connection from="left0A0.200.00" to="A0top0" fromLane="2" toLane="1" via=":A0_15_0" tl="A0" linkIndex="15" dir="l" state="o"/>
    <connection from="right0C0" to="right0C0.200.00" fromLane="0" toLane="0" via=":right0C0.200.00_0_0" dir="s" state="M"/>
    <connection from="right0C0" to="right0C0.200.00" fromLane="1" toLane="1" via=":right0C0.200.00_0_1" dir="s" state="M"/>
    <connection from="right0C0" to="right0C0.200.00" fromLane="1" toLane="2" via=":right0C0.200.00_0_2" dir="s" state="M"/>
    <connection from="right0C0.200.00" to="C0top2" fromLane="0" toLane="0" via=":C0_4_0" tl="C0" linkIndex="4" dir="r" state="o"/>
    <connection from="right0C0.200.00" to="C0B0" fromLane="0" toLane="0" via=":C0_5_0" tl="C0" linkIndex="5" dir="s" state="o"/>
    <connection from="right0C0.200.00" to="C0B0" fromLane="1" toLane="1" via=":C0_5_1" tl="C0" linkIndex="6" dir="s" state="o"/>
    <connection from="right0C0.200.00" to="C0bottom2" fromLane="2" toLane="1" via=":C0_7_0" tl="C0" linkIndex="7" dir="l" state="o"/>
    <connection from="top0A0" to="top0A0.200.00" fromLane="0" toLane="0" via=":top0A0.200.00_0_0" dir="s" state="M"/>
    <connection from="top0A0" to="top0A0.200.00" fromLane="1" toLane="1" via=":top0A0.200.00_0_1" dir="s" state="M"/>
    <connection from="top0A0" to="top0A0.200.00" fromLane="1" toLane="2" via=":top0A0.200.00_0_2" dir="s" state="M"/>
    <connection from="top0A0.200.00" to="A0left0" fromLane="0" toLane="0" via=":A0_0_0" tl="A0" linkIndex="0" dir="r" state="O"/>
    <connection from="top0A0.200.00" to="A0bottom0" fromLane="0" toLane="0" via=":A0_1_0" tl="A0" linkIndex="1" dir="s" state="O"/>
    <connection from="top0A0.200.00" to="A0bottom0" fromLane="1" toLane="1" via=":A0_1_1" tl="A0" linkIndex="2" dir="s" state="O"/>
    <connection from="top0A0.200.00" to="A0B0" fromLane="2" toLane="1" via=":A0_3_0" tl="A0" linkIndex="3" dir="l" state="o"/>
    <connection from="top1B0" to="top1B0.200.00" fromLane="0" toLane="0" via=":top1B0.200.00_0_0" dir="s" state="M"/>
    <connection from="top1B0" to="top1B0.200.00" fromLane="1" toLane="1" via=":top1B0.200.00_0_1" dir="s" state="M"/>
    <connection from="top1B0" to="top1B0.200.00" fromLane="1" toLane="2" via=":top1B0.200.00_0_2" dir="s" state="M"/>
    <connection from="top1B0.200.00" to="B0A0" fromLane="0" toLane="0" via=":B0_0_0" tl="B0" linkIndex="0" dir="r" state="O"/>
    <connection from="top1B0.200.00" to="B0bottom1" fromLane="0" toLane="0" via=":B0_1_0" tl="B0" linkIndex="1" dir="s" state="O"/>
    <connection from="top1B0.200.00" to="B0bottom1" fromLane="1" toLane="1" via=":B0_1_1" tl="B0" linkIndex="2" dir="s" state="O"/>
    <connection from="top1B0.200.00" to="B0C0" fromLane="2" toLane="1" via=":B0_3_0" tl="B0" linkIndex="3" dir="l" state="o"/>
    <connection from="top2C0" to="top2C0.200.00" fromLane="0" toLane="0" via=":top2C0.200.00_0_0" dir="s" state="M"/>
    <connection from="top2C0" to="top2C0.200.00" fromLane="1" toLane="1" via=":top2C0.200.00_0_1" dir="s" state="M"/>
    <connection from="top2C0" to="top2C0.200.00" fromLane="1" toLane="2" via=":top2C0.200.00_0_2" dir="s" state="M"/>
    <connection from="top2C0.200.00" to="C0B0" fromLane="0" toLane="0" via=":C0_0_0" tl="C0" linkIndex="0" dir="r" state="O"/>
    <connection from="top2C0.200.00" to="C0bottom2" fromLane="0" toLane="0" via=":C0_1_0" tl="C0" linkIndex="1" dir="s" state="O"/>
    <connection from="top2C0.200.00" to="C0bottom2" fromLane="1" toLane="1" via=":C0_1_1" tl="C0" linkIndex="2" dir="s" state="O"/>
    <connection from="top2C0.200.00" to="C0right0" fromLane="2" toLane="1" via=":C0_3_0" tl="C0" linkIndex="3" dir="l" state="o"/>

    <connection from=":A0_0" to="A0left0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":A0_1" to="A0bottom0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A0_1" to="A0bottom0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":A0_3" to="A0B0" fromLane="0" toLane="1" via=":A0_16_0" dir="l" state="m"/>
    <connection from=":A0_16" to="A0B0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A0_4" to="A0top0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":A0_5" to="A0left0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A0_5" to="A0left0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":A0_7" to="A0bottom0" fromLane="0" toLane="1" via=":A0_17_0" dir="l" state="m"/>
    <connection from=":A0_17" to="A0bottom0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A0_8" to="A0B0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":A0_9" to="A0top0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A0_9" to="A0top0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":A0_11" to="A0left0" fromLane="0" toLane="1" via=":A0_18_0" dir="l" state="m"/>
    <connection from=":A0_18" to="A0left0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A0_12" to="A0bottom0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":A0_13" to="A0B0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A0_13" to="A0B0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":A0_15" to="A0top0" fromLane="0" toLane="1" via=":A0_19_0" dir="l" state="m"/>
    <connection from=":A0_19" to="A0top0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":A0B0.200.00_0" to="A0B0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":A0B0.200.00_0" to="A0B0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":A0B0.200.00_0" to="A0B0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":B0_0" to="B0A0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":B0_1" to="B0bottom1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_1" to="B0bottom1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":B0_3" to="B0C0" fromLane="0" toLane="1" via=":B0_16_0" dir="l" state="m"/>
    <connection from=":B0_16" to="B0C0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B0_4" to="B0top1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":B0_5" to="B0A0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_5" to="B0A0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":B0_7" to="B0bottom1" fromLane="0" toLane="1" via=":B0_17_0" dir="l" state="m"/>
    <connection from=":B0_17" to="B0bottom1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B0_8" to="B0C0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":B0_9" to="B0top1" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_9" to="B0top1" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":B0_11" to="B0A0" fromLane="0" toLane="1" via=":B0_18_0" dir="l" state="m"/>
    <connection from=":B0_18" to="B0A0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B0_12" to="B0bottom1" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":B0_13" to="B0C0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0_13" to="B0C0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":B0_15" to="B0top1" fromLane="0" toLane="1" via=":B0_19_0" dir="l" state="m"/>
    <connection from=":B0_19" to="B0top1" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":B0A0.200.00_0" to="B0A0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0A0.200.00_0" to="B0A0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":B0A0.200.00_0" to="B0A0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":B0C0.200.00_0" to="B0C0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":B0C0.200.00_0" to="B0C0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":B0C0.200.00_0" to="B0C0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":C0_0" to="C0B0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C0_1" to="C0bottom2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0_1" to="C0bottom2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C0_3" to="C0right0" fromLane="0" toLane="1" via=":C0_16_0" dir="l" state="m"/>
    <connection from=":C0_16" to="C0right0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C0_4" to="C0top2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C0_5" to="C0B0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0_5" to="C0B0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C0_7" to="C0bottom2" fromLane="0" toLane="1" via=":C0_17_0" dir="l" state="m"/>
    <connection from=":C0_17" to="C0bottom2" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C0_8" to="C0right0" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C0_9" to="C0top2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0_9" to="C0top2" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C0_11" to="C0B0" fromLane="0" toLane="1" via=":C0_18_0" dir="l" state="m"/>
    <connection from=":C0_18" to="C0B0" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C0_12" to="C0bottom2" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C0_13" to="C0right0" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0_13" to="C0right0" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C0_15" to="C0top2" fromLane="0" toLane="1" via=":C0_19_0" dir="l" state="m"/>
    <connection from=":C0_19" to="C0top2" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C0B0.200.00_0" to="C0B0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C0B0.200.00_0" to="C0B0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C0B0.200.00_0" to="C0B0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":bottom0A0.200.00_0" to="bottom0A0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":bottom0A0.200.00_0" to="bottom0A0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":bottom0A0.200.00_0" to="bottom0A0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":bottom1B0.200.00_0" to="bottom1B0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":bottom1B0.200.00_0" to="bottom1B0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":bottom1B0.200.00_0" to="bottom1B0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":bottom2C0.200.00_0" to="bottom2C0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":bottom2C0.200.00_0" to="bottom2C0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":bottom2C0.200.00_0" to="bottom2C0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":left0A0.200.00_0" to="left0A0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":left0A0.200.00_0" to="left0A0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":left0A0.200.00_0" to="left0A0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":right0C0.200.00_0" to="right0C0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":right0C0.200.00_0" to="right0C0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":right0C0.200.00_0" to="right0C0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":top0A0.200.00_0" to="top0A0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":top0A0.200.00_0" to="top0A0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":top0A0.200.00_0" to="top0A0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":top1B0.200.00_0" to="top1B0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":top1B0.200.00_0" to="top1B0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":top1B0.200.00_0" to="top1B0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":top2C0.200.00_0" to="top2C0.200.00" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":top2C0.200.00_0" to="top2C0.200.00" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":top2C0.200.00_0" to="top2C0.200.00" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
