<!-- The ETHERNET object's config of the simulator's RSI context (robot/rsi/README.md).
     Copy to C:\KRC\ROBOTER\Config\User\Common\SensorInterface\ on the KR C4.
     IP_NUMBER/PORT: the PC running the bridge ([plant.rsi] listen). The bridge reads SENTYPE and
     the RECEIVE tag names from this file, so a site's own names work. -->
<ROOT>
  <CONFIG>
    <IP_NUMBER>127.0.0.1</IP_NUMBER>
    <PORT>49152</PORT>
    <SENTYPE>RMS</SENTYPE>
    <ONLYSEND>FALSE</ONLYSEND>
  </CONFIG>
  <SEND>
    <ELEMENTS>
      <ELEMENT TAG="DEF_AIPos" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_EIPos" TYPE="DOUBLE" INDX="INTERNAL" />
      <ELEMENT TAG="DEF_Delay" TYPE="LONG" INDX="INTERNAL" />
    </ELEMENTS>
  </SEND>
  <RECEIVE>
    <ELEMENTS>
      <ELEMENT TAG="AKorr.A1" TYPE="DOUBLE" INDX="1" HOLDON="1" />
      <ELEMENT TAG="AKorr.A2" TYPE="DOUBLE" INDX="2" HOLDON="1" />
      <ELEMENT TAG="AKorr.A3" TYPE="DOUBLE" INDX="3" HOLDON="1" />
      <ELEMENT TAG="AKorr.A4" TYPE="DOUBLE" INDX="4" HOLDON="1" />
      <ELEMENT TAG="AKorr.A5" TYPE="DOUBLE" INDX="5" HOLDON="1" />
      <ELEMENT TAG="AKorr.A6" TYPE="DOUBLE" INDX="6" HOLDON="1" />
      <ELEMENT TAG="EKorr.E1" TYPE="DOUBLE" INDX="7" HOLDON="1" />
      <ELEMENT TAG="Stop" TYPE="BOOL" INDX="8" HOLDON="1" />
    </ELEMENTS>
  </RECEIVE>
</ROOT>
